// Volumetric diffusion of the signed distance into the unseen space next to
// the observed surface, solved to convergence (ops.h).
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "ops/detail/diffuse.h"
#include "ops/ops.h"

namespace holefill::ops {
namespace {

using detail::Region;
using volume::Element;
using volume::State;
using Matrix = Eigen::SparseMatrix<float, Eigen::RowMajor>;

// InputError for options out of range.
void check_options(const DiffuseOptions& opts) {
  if (opts.reach < 1 || opts.reach > kMaxDiffuseReach)
    throw InputError("diffuse: reach " + std::to_string(opts.reach) + " not in [1, " +
                     std::to_string(kMaxDiffuseReach) + "]");
  if (!(opts.tolerance > 0 && opts.tolerance < 1))
    throw InputError("diffuse: tolerance " + std::to_string(opts.tolerance) + " not in (0, 1)");
  if (!(opts.normal_conductance > 0 && opts.normal_conductance <= 1))
    throw InputError("diffuse: normal_conductance " + std::to_string(opts.normal_conductance) + " not in (0, 1]");
}

// `box` grown by one voxel and clipped to the grid, read from `volume`
// (the normals only with_normals, normalised).
Region read_region(const volume::Volume& volume, const Box& box, bool with_normals) {
  const Dims d = volume.dims();
  Region r;
  r.box = intersect(Box{box.x0 - 1, box.x1 + 1, box.y0 - 1, box.y1 + 1, box.z0 - 1, box.z1 + 1}, Box::of(d));
  r.nx = r.box.x1 - r.box.x0 + 1;
  r.ny = r.box.y1 - r.box.y0 + 1;
  r.nz = r.box.z1 - r.box.z0 + 1;
  const std::size_t count = static_cast<std::size_t>(r.nx) * r.ny * r.nz;
  r.states.resize(count);
  r.distance.resize(count, 0.0f);
  if (with_normals) r.normal.resize(count);
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  for (int z = r.box.z0; z <= r.box.z1; ++z)
    for (int y = r.box.y0; y <= r.box.y1; ++y) {
      volume.read_line(y, z, line);
      for (int x = r.box.x0; x <= r.box.x1; ++x) {
        const auto k = static_cast<std::size_t>(r.index(x, y, z));
        r.states[k] = line[static_cast<std::size_t>(x)].state;
        r.distance[k] = line[static_cast<std::size_t>(x)].distance_voxels();
        if (with_normals) r.normal[k] = normalized(line[static_cast<std::size_t>(x)].normal());
      }
    }
  return r;
}

constexpr int kOffsets[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
// Normal-guided diffusion also couples the twelve edge neighbours: with the
// faces alone a conductance per axis is a diagonal tensor, which cannot
// tell a normal at +45 degrees between two axes from one at -45.
constexpr int kEdgeOffsets[12][3] = {{-1, -1, 0}, {1, -1, 0}, {-1, 1, 0},  {1, 1, 0},  {-1, 0, -1}, {1, 0, -1},
                                     {-1, 0, 1},  {1, 0, 1},  {0, -1, -1}, {0, 1, -1}, {0, -1, 1},  {0, 1, 1}};

// The conductance of the link from a voxel along lattice offset `o` (length
// squared `length2`, 1 or 2) where the surface's normal is `normal`:
// kappa(u) / |o|^2 with kappa(u) = 1 - (1 - c) (n . u)^2 for the link's unit
// direction u, the directional diffusivity of the tensor I - (1 - c) n n^T,
// which diffuses along the tangent plane and holds back (by c) across it.
// With faces at 1 and edges at 1/2 the isotropic stencil's second moment is
// the identity's (6 in each axis). Without a normal: the plain Laplacian's
// face link (1) and no edge link, so that normal-guided diffusion without
// normals is plain diffusion to the bit.
float conductance(const int o[3], int length2, Vec3f normal, float normal_conductance) {
  if (normal.x == 0 && normal.y == 0 && normal.z == 0) return length2 == 1 ? 1.0f : 0.0f;
  const float along =
      (normal.x * static_cast<float>(o[0]) + normal.y * static_cast<float>(o[1]) + normal.z * static_cast<float>(o[2]));
  const float kappa = 1.0f - (1.0f - normal_conductance) * along * along / static_cast<float>(length2);
  return kappa / static_cast<float>(length2);
}

// Conjugate gradients to a relative residual of `tolerance`, at most
// max(1000, 100 * reach) iterations; the iterations, residual and whether
// it converged go to `result`. Every unknown is within `reach` steps of a
// fixed value, so the system is definite and converges in some tens of
// iterations per voxel of reach.
Eigen::VectorXf solve_band(const detail::BandSystem& system, double tolerance, int reach, DiffuseResult& result) {
  Eigen::ConjugateGradient<Matrix, Eigen::Lower | Eigen::Upper> solver;
  solver.setTolerance(static_cast<float>(tolerance));
  solver.setMaxIterations(std::max<Eigen::Index>(1000, 100 * reach));
  solver.compute(system.matrix);
  Eigen::VectorXf solved = solver.solve(system.rhs);
  result.iterations = static_cast<int>(solver.iterations());
  result.residual = solver.error();
  result.converged = solver.info() == Eigen::Success;
  return solved;
}

// Every unknown becomes SEEN with weight 0 (a distance the fill derived,
// not observed), with no normal, or with the normal carried in from the
// rim when guided; the lines that change are replaced whole (kept in
// result.undo with keep_undo), and result.voxels_changed counts them.
void write_band(volume::Volume& volume, const Region& region, const std::vector<std::int64_t>& band,
                const Eigen::VectorXf& solved, bool guided, bool keep_undo, DiffuseResult& result) {
  std::vector<Element> line(static_cast<std::size_t>(volume.dims().x));
  std::size_t next = 0;
  while (next < band.size()) {
    const auto [x0, y, z] = region.coordinates(band[next]);
    volume.read_line(y, z, line);
    for (; next < band.size(); ++next) {
      const auto [x, ny, nz] = region.coordinates(band[next]);
      if (ny != y || nz != z) break;
      line[static_cast<std::size_t>(x)] =
          Element::seen(solved[static_cast<Eigen::Index>(next)], 0.0f,
                        guided ? region.normal[static_cast<std::size_t>(band[next])] : Vec3f{});
      ++result.voxels_changed;
    }
    volume::EncodedLine encoded = volume::EncodedLine::encode(line);
    volume.exchange_line(y, z, encoded);
    if (keep_undo) result.undo.lines.push_back({y, z, std::move(encoded)});
  }
}

}  // namespace

namespace detail {

std::vector<std::int64_t> find_band(Region& region, const Box& box, int reach, bool guided) {
  // Breadth first from every SEEN voxel of the grown box.
  std::vector<std::uint8_t> reached(region.states.size(), 0);
  std::vector<std::int64_t> frontier;
  for (int z = region.box.z0; z <= region.box.z1; ++z)
    for (int y = region.box.y0; y <= region.box.y1; ++y)
      for (int x = region.box.x0; x <= region.box.x1; ++x) {
        const std::int64_t k = region.index(x, y, z);
        if (region.states[static_cast<std::size_t>(k)] == State::kSeen) frontier.push_back(k);
      }
  std::vector<std::int64_t> band;
  for (int step = 1; step <= reach && !frontier.empty(); ++step) {
    std::vector<std::int64_t> next;
    for (const std::int64_t k : frontier) {
      const auto [x, y, z] = region.coordinates(k);
      for (const auto& o : kOffsets) {
        const int nx = x + o[0], ny = y + o[1], nz = z + o[2];
        if (!box.contains(nx, ny, nz)) continue;
        const std::int64_t n = region.index(nx, ny, nz);
        if (region.states[static_cast<std::size_t>(n)] != State::kUnseen || reached[static_cast<std::size_t>(n)])
          continue;
        reached[static_cast<std::size_t>(n)] = static_cast<std::uint8_t>(step);
        next.push_back(n);
        band.push_back(n);
      }
    }
    // The normals carried into the hole from its rim: each voxel of this
    // step takes the mean of its face neighbours' normals from the steps
    // before (SEEN voxels at step 0), so the result does not depend on the
    // search's order.
    if (guided)
      for (const std::int64_t k : next) {
        const auto [x, y, z] = region.coordinates(k);
        Vec3f sum{};
        for (const auto& o : kOffsets) {
          const int nx = x + o[0], ny = y + o[1], nz = z + o[2];
          if (!region.box.contains(nx, ny, nz)) continue;
          const auto n = static_cast<std::size_t>(region.index(nx, ny, nz));
          const bool earlier = region.states[n] == State::kSeen ||
                               (region.states[n] == State::kUnseen && reached[n] > 0 && reached[n] < step);
          if (earlier) sum += region.normal[n];
        }
        region.normal[static_cast<std::size_t>(k)] = normalized(sum);
      }
    frontier.swap(next);
  }
  std::sort(band.begin(), band.end());  // unknowns in scan order: the result does not depend on the search
  return band;
}

// Rows are built in order straight into the compressed matrix, in single
// precision: a band of millions of voxels costs some 60 bytes each.
BandSystem band_system(const Region& region, const std::vector<std::int64_t>& band, Dims grid, bool guided,
                       float normal_conductance) {
  const Dims d = grid;
  std::vector<std::int32_t> unknown(region.states.size(), -1);
  for (std::size_t i = 0; i < band.size(); ++i)
    unknown[static_cast<std::size_t>(band[i])] = static_cast<std::int32_t>(i);
  const auto n = static_cast<Eigen::Index>(band.size());
  BandSystem system{Matrix(n, n), Eigen::VectorXf::Zero(n)};
  Matrix& laplacian = system.matrix;
  Eigen::VectorXf& rhs = system.rhs;
  laplacian.reserve(Eigen::VectorXi::Constant(n, guided ? 19 : 7));
  std::array<std::pair<int, float>, 19> entries{};  // up to 18 unknown neighbours and the diagonal
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k_self = static_cast<std::size_t>(band[static_cast<std::size_t>(i)]);
    // Named ints, not a structured binding: the lambda below captures them,
    // which clang before 16 refuses for bindings (the fuzzers build with it).
    const std::array<int, 3> at = region.coordinates(band[static_cast<std::size_t>(i)]);
    const int x = at[0], y = at[1], z = at[2];
    float degree = 0;
    int count = 0;
    const auto link = [&](const int o[3], int length2) {
      const int nx = x + o[0], ny = y + o[1], nz = z + o[2];
      const bool beyond = nx < 0 || ny < 0 || nz < 0 || nx >= d.x || ny >= d.y || nz >= d.z;
      const std::size_t k = beyond ? 0 : static_cast<std::size_t>(region.index(nx, ny, nz));
      if (!beyond && region.states[k] == State::kUnseen && unknown[k] < 0) return;  // no flux
      // The link's normal: the mean of both ends' where the other end has one.
      Vec3f normal{};
      if (guided) {
        normal = region.normal[k_self];
        if (!beyond && region.states[k] != State::kEmpty) normal = normalized(normal + region.normal[k]);
      }
      const float c = conductance(o, length2, normal, normal_conductance);
      if (c == 0) return;
      degree += c;
      if (beyond || region.states[k] == State::kEmpty)
        rhs[i] += c;
      else if (region.states[k] == State::kSeen)
        rhs[i] += c * region.distance[k];
      else
        entries[static_cast<std::size_t>(count++)] = {unknown[k], -c};
    };
    for (const auto& o : kOffsets) link(o, 1);
    if (guided)
      for (const auto& o : kEdgeOffsets) link(o, 2);
    entries[static_cast<std::size_t>(count)] = {static_cast<int>(i), degree};
    // Columns in order for the row-major inserts (19 at most: insertion).
    for (int a = 1; a <= count; ++a)
      for (int b = a;
           b > 0 && entries[static_cast<std::size_t>(b - 1)].first > entries[static_cast<std::size_t>(b)].first; --b)
        std::swap(entries[static_cast<std::size_t>(b - 1)], entries[static_cast<std::size_t>(b)]);
    for (int c = 0; c <= count; ++c)
      laplacian.insert(i, entries[static_cast<std::size_t>(c)].first) = entries[static_cast<std::size_t>(c)].second;
  }
  laplacian.makeCompressed();
  return system;
}

}  // namespace detail

DiffuseOptions diffuse_options(const Step& step, std::optional<Box> box) {
  return {.reach = step.sweeps, .box = box, .normal_guided = step.op == Operator::kDiffuseNormal};
}

// The phases, in order: the region read, the band of unknowns found (and,
// guided, the normals carried into it), the Laplace system built, solved,
// and written back.
DiffuseResult diffuse(volume::Volume& volume, const DiffuseOptions& opts) {
  check_options(opts);
  const auto report = [&](double fraction) {
    if (opts.progress) opts.progress("diffuse", fraction);
  };
  const Dims d = volume.dims();
  const Box interior{1, d.x - 2, 1, d.y - 2, 1, d.z - 2};
  const Box box = intersect(opts.box.value_or(Box::of(d)), interior);
  DiffuseResult result;
  if (box.is_empty()) return result;
  report(0);
  const bool guided = opts.normal_guided;
  Region region = read_region(volume, box, guided);
  const std::vector<std::int64_t> band = detail::find_band(region, box, opts.reach, guided);
  result.unknowns = static_cast<std::int64_t>(band.size());
  if (band.empty()) return result;
  report(0.2);
  const detail::BandSystem system = detail::band_system(region, band, d, guided, opts.normal_conductance);
  report(0.3);
  const Eigen::VectorXf solved = solve_band(system, opts.tolerance, opts.reach, result);
  report(0.8);
  write_band(volume, region, band, solved, guided, opts.keep_undo, result);
  report(1);
  return result;
}

}  // namespace holefill::ops
