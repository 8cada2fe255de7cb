// Volumetric diffusion of the signed distance into the unseen space next to
// the observed surface, solved to convergence (ops.h).
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "ops/ops.h"

namespace holefill::ops {
namespace {

using volume::Element;
using volume::State;

// The box grown by one voxel (its neighbours), clipped to the grid, held
// dense: states and distances.
struct Region {
  Box box;  // the grown box
  int nx = 0, ny = 0, nz = 0;
  std::vector<State> states;
  std::vector<float> distance;

  std::int64_t index(int x, int y, int z) const {
    return (x - box.x0) + std::int64_t{nx} * ((y - box.y0) + std::int64_t{ny} * (z - box.z0));
  }
};

Region read_region(const volume::Volume& volume, const Box& box) {
  const Dims d = volume.dims();
  Region r;
  r.box = intersect(Box{box.x0 - 1, box.x1 + 1, box.y0 - 1, box.y1 + 1, box.z0 - 1, box.z1 + 1}, Box::of(d));
  r.nx = r.box.x1 - r.box.x0 + 1;
  r.ny = r.box.y1 - r.box.y0 + 1;
  r.nz = r.box.z1 - r.box.z0 + 1;
  const std::size_t count = static_cast<std::size_t>(r.nx) * r.ny * r.nz;
  r.states.resize(count);
  r.distance.resize(count, 0.0f);
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  for (int z = r.box.z0; z <= r.box.z1; ++z)
    for (int y = r.box.y0; y <= r.box.y1; ++y) {
      volume.read_line(y, z, line);
      for (int x = r.box.x0; x <= r.box.x1; ++x) {
        const auto k = static_cast<std::size_t>(r.index(x, y, z));
        r.states[k] = line[static_cast<std::size_t>(x)].state;
        r.distance[k] = line[static_cast<std::size_t>(x)].distance_voxels();
      }
    }
  return r;
}

constexpr int kOffsets[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};

}  // namespace

DiffuseResult diffuse(volume::Volume& volume, const DiffuseOptions& opts) {
  if (opts.reach < 1 || opts.reach > kMaxDiffuseReach)
    throw InputError("diffuse: reach " + std::to_string(opts.reach) + " not in [1, " +
                     std::to_string(kMaxDiffuseReach) + "]");
  if (!(opts.tolerance > 0 && opts.tolerance < 1))
    throw InputError("diffuse: tolerance " + std::to_string(opts.tolerance) + " not in (0, 1)");
  const auto report = [&](double fraction) {
    if (opts.progress) opts.progress("diffuse", fraction);
  };
  const Dims d = volume.dims();
  const Box interior{1, d.x - 2, 1, d.y - 2, 1, d.z - 2};
  const Box box = intersect(opts.box.value_or(Box::of(d)), interior);
  DiffuseResult result;
  if (box.is_empty()) return result;
  report(0);
  const Region region = read_region(volume, box);
  const auto in_box = [&](int x, int y, int z) {
    return x >= box.x0 && x <= box.x1 && y >= box.y0 && y <= box.y1 && z >= box.z0 && z <= box.z1;
  };

  // The unknowns: UNSEEN voxels of the box within `reach` face steps of a
  // SEEN voxel, through UNSEEN voxels (breadth first from every SEEN voxel
  // of the grown box).
  std::vector<std::uint8_t> reached(region.states.size(), 0);
  std::vector<std::int64_t> frontier;
  for (int z = region.box.z0; z <= region.box.z1; ++z)
    for (int y = region.box.y0; y <= region.box.y1; ++y)
      for (int x = region.box.x0; x <= region.box.x1; ++x) {
        const std::int64_t k = region.index(x, y, z);
        if (region.states[static_cast<std::size_t>(k)] == State::kSeen) frontier.push_back(k);
      }
  const auto coordinates = [&](std::int64_t k) {
    const int x = static_cast<int>(k % region.nx) + region.box.x0;
    const std::int64_t rest = k / region.nx;
    return std::array<int, 3>{x, static_cast<int>(rest % region.ny) + region.box.y0,
                              static_cast<int>(rest / region.ny) + region.box.z0};
  };
  std::vector<std::int64_t> band;
  for (int step = 1; step <= opts.reach && !frontier.empty(); ++step) {
    std::vector<std::int64_t> next;
    for (const std::int64_t k : frontier) {
      const auto [x, y, z] = coordinates(k);
      for (const auto& o : kOffsets) {
        const int nx = x + o[0], ny = y + o[1], nz = z + o[2];
        if (!in_box(nx, ny, nz)) continue;
        const std::int64_t n = region.index(nx, ny, nz);
        if (region.states[static_cast<std::size_t>(n)] != State::kUnseen || reached[static_cast<std::size_t>(n)])
          continue;
        reached[static_cast<std::size_t>(n)] = 1;
        next.push_back(n);
        band.push_back(n);
      }
    }
    frontier.swap(next);
  }
  std::sort(band.begin(), band.end());  // unknowns in scan order: the result does not depend on the search
  result.unknowns = static_cast<std::int64_t>(band.size());
  if (band.empty()) return result;
  std::vector<std::int32_t> unknown(region.states.size(), -1);
  for (std::size_t i = 0; i < band.size(); ++i)
    unknown[static_cast<std::size_t>(band[i])] = static_cast<std::int32_t>(i);
  report(0.2);

  // The discrete Laplace equation at every unknown: SEEN neighbours hold
  // their distances, EMPTY ones (carved, or labelled outside) and the space
  // beyond the grid +1 voxel (outside, as extraction counts them), UNSEEN
  // ones outside the band or the box are left out (no flux through them).
  // Rows are built in order straight into the compressed matrix, in single
  // precision: a band of millions of voxels costs some 60 bytes each.
  using Matrix = Eigen::SparseMatrix<float, Eigen::RowMajor>;
  const auto n = static_cast<Eigen::Index>(band.size());
  Matrix laplacian(n, n);
  laplacian.reserve(Eigen::VectorXi::Constant(n, 7));
  Eigen::VectorXf rhs = Eigen::VectorXf::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto [x, y, z] = coordinates(band[static_cast<std::size_t>(i)]);
    int degree = 0;
    std::array<int, 7> columns{};  // up to six unknown neighbours and the diagonal
    int count = 0;
    for (const auto& o : kOffsets) {
      const int nx = x + o[0], ny = y + o[1], nz = z + o[2];
      if (nx < 0 || ny < 0 || nz < 0 || nx >= d.x || ny >= d.y || nz >= d.z) {
        rhs[i] += 1.0f;
        ++degree;
        continue;
      }
      const auto k = static_cast<std::size_t>(region.index(nx, ny, nz));
      switch (region.states[k]) {
        case State::kSeen:
          rhs[i] += region.distance[k];
          ++degree;
          break;
        case State::kEmpty:
          rhs[i] += 1.0f;
          ++degree;
          break;
        case State::kUnseen:
          if (unknown[k] >= 0) {
            columns[static_cast<std::size_t>(count++)] = unknown[k];
            ++degree;
          }
          break;
      }
    }
    columns[static_cast<std::size_t>(count)] = static_cast<int>(i);
    // Columns in order for the row-major inserts (seven at most: insertion).
    for (int a = 1; a <= count; ++a)
      for (int b = a; b > 0 && columns[static_cast<std::size_t>(b - 1)] > columns[static_cast<std::size_t>(b)]; --b)
        std::swap(columns[static_cast<std::size_t>(b - 1)], columns[static_cast<std::size_t>(b)]);
    for (int c = 0; c <= count; ++c) {
      const int column = columns[static_cast<std::size_t>(c)];
      laplacian.insert(i, column) = column == i ? static_cast<float>(degree) : -1.0f;
    }
  }
  laplacian.makeCompressed();
  std::vector<std::int32_t>().swap(unknown);
  report(0.3);

  // Conjugate gradients to a relative residual of opts.tolerance. Every
  // unknown is within `reach` steps of a fixed value, so the system is
  // definite and converges in some tens of iterations per voxel of reach.
  Eigen::ConjugateGradient<Matrix, Eigen::Lower | Eigen::Upper> solver;
  solver.setTolerance(static_cast<float>(opts.tolerance));
  solver.setMaxIterations(std::max<Eigen::Index>(1000, 100 * opts.reach));
  solver.compute(laplacian);
  const Eigen::VectorXf solved = solver.solve(rhs);
  result.iterations = static_cast<int>(solver.iterations());
  result.residual = solver.error();
  result.converged = solver.info() == Eigen::Success;
  report(0.8);

  // Every unknown becomes SEEN with weight 0 (a distance the fill derived,
  // not observed) and no normal; the lines that change are replaced whole.
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  std::size_t next = 0;
  while (next < band.size()) {
    const auto [x0, y, z] = coordinates(band[next]);
    volume.read_line(y, z, line);
    for (; next < band.size(); ++next) {
      const auto [x, ny, nz] = coordinates(band[next]);
      if (ny != y || nz != z) break;
      line[static_cast<std::size_t>(x)] = Element::seen(solved[static_cast<Eigen::Index>(next)], 0.0f, {});
      ++result.voxels_changed;
    }
    volume::EncodedLine encoded = volume::EncodedLine::encode(line);
    volume.exchange_line(y, z, encoded);
    if (opts.keep_undo) result.undo.lines.push_back({y, z, std::move(encoded)});
  }
  report(1);
  return result;
}

}  // namespace holefill::ops
