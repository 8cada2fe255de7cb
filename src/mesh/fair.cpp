// Fairing of free regions of a mesh by a sparse solve (mesh.h).
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <string>

#include "core/parallel.h"
#include "mesh/mesh.h"

namespace holefill::mesh {
namespace {

// Compressed rows of vertex numbers or triangle numbers, one row per mesh
// vertex (rows of vertices not asked for are empty).
struct Adjacency {
  std::vector<std::uint32_t> offsets;  // size V + 1
  std::vector<std::uint32_t> neighbours;
  std::span<const std::uint32_t> of(std::uint32_t v) const {
    return {neighbours.data() + offsets[v], neighbours.data() + offsets[v + 1]};
  }
};

// The triangles round each vertex marked `needed` (other rows empty).
Adjacency triangles_around(const Mesh& mesh, const std::vector<std::uint8_t>& needed) {
  const std::size_t n = mesh.positions.size();
  Adjacency around;
  around.offsets.assign(n + 1, 0);
  for (const auto& t : mesh.triangles)
    for (const std::uint32_t v : t)
      if (needed[v]) ++around.offsets[v + 1];
  for (std::size_t v = 0; v < n; ++v) around.offsets[v + 1] += around.offsets[v];
  around.neighbours.resize(around.offsets[n]);
  std::vector<std::uint32_t> fill(around.offsets.begin(), around.offsets.end() - 1);
  for (std::uint32_t t = 0; t < mesh.triangles.size(); ++t)
    for (const std::uint32_t v : mesh.triangles[t])
      if (needed[v]) around.neighbours[fill[v]++] = t;
  return around;
}

// The neighbours of the same vertices: the other corners of the triangles
// round them, each once, in order.
Adjacency neighbours_from(const Mesh& mesh, const Adjacency& around) {
  const std::size_t n = mesh.positions.size();
  Adjacency adj;
  adj.offsets.assign(n + 1, 0);
  std::vector<std::uint32_t> row;
  for (std::uint32_t v = 0; v < n; ++v) {
    row.clear();
    for (const std::uint32_t t : around.of(v))
      for (const std::uint32_t w : mesh.triangles[t])
        if (w != v) row.push_back(w);
    std::sort(row.begin(), row.end());
    row.erase(std::unique(row.begin(), row.end()), row.end());
    adj.neighbours.insert(adj.neighbours.end(), row.begin(), row.end());
    adj.offsets[v + 1] = static_cast<std::uint32_t>(adj.neighbours.size());
  }
  return adj;
}

using SparseMatrix = Eigen::SparseMatrix<double>;

// One region's vertices: its free vertices first (free_count of them),
// then the fixed vertices around it, ring by ring; and the triangles whose
// three vertices are all among them.
struct Local {
  std::vector<std::uint32_t> vertices;
  std::size_t free_count = 0;
  std::size_t near_count = 0;  // the free vertices and the fixed ones within two rings of them
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

// Global -> local vertex numbers of one region, kept in an array of the
// mesh's size that each thread reuses: the entries set here are reset when
// the region is done, so a region costs what its own vertices cost.
class LocalIndex {
 public:
  LocalIndex(std::vector<std::int32_t>& slots, std::span<const std::uint32_t> vertices)
      : slots_(slots), vertices_(vertices) {
    for (std::size_t i = 0; i < vertices.size(); ++i) slots_[vertices[i]] = static_cast<std::int32_t>(i);
  }
  LocalIndex(const LocalIndex&) = delete;
  LocalIndex& operator=(const LocalIndex&) = delete;
  ~LocalIndex() {
    for (const std::uint32_t v : vertices_) slots_[v] = -1;
  }
  std::int32_t operator()(std::uint32_t v) const { return slots_[v]; }  // -1: not in the region

 private:
  std::vector<std::int32_t>& slots_;
  std::span<const std::uint32_t> vertices_;
};

// Fallback for regions that are no height field: the combinatorial
// Laplacian on the mesh itself, all three coordinates, tangent continuity.
// `reach` rings of fixed vertices must be in local (the stencil's).
bool solve_on_mesh(const Adjacency& adj, const Local& region, std::vector<std::int32_t>& slots,
                   std::vector<Vec3f>& positions) {
  const std::span<const std::uint32_t> local(region.vertices.data(), region.near_count);
  const auto size = static_cast<Eigen::Index>(local.size());
  const auto nf = static_cast<Eigen::Index>(region.free_count);
  if (size == nf) return false;
  const LocalIndex local_of(slots, local);
  // K = D - A on the free vertices and two rings of fixed ones (the rows
  // of the outer ring lose their neighbours beyond it, which the rows of
  // K D^-1 K for the free vertices never reach), and D^-1 with the true
  // degrees.
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::VectorXd inverse_degree(size);
  for (Eigen::Index i = 0; i < size; ++i) {
    const auto row = adj.of(local[static_cast<std::size_t>(i)]);
    inverse_degree[i] = row.empty() ? 0.0 : 1.0 / static_cast<double>(row.size());
    triplets.emplace_back(i, i, static_cast<double>(row.size()));
    for (const std::uint32_t w : row)
      if (const std::int32_t j = local_of(w); j >= 0) triplets.emplace_back(i, j, -1.0);
  }
  SparseMatrix k(size, size);
  k.setFromTriplets(triplets.begin(), triplets.end());
  const SparseMatrix k_free_rows = k.topRows(nf);
  const SparseMatrix energy = k_free_rows * inverse_degree.asDiagonal() * k;  // rows of K D^-1 K

  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < nf; ++i) {
    const Vec3f& p = positions[local[static_cast<std::size_t>(i)]];
    centre += Eigen::Vector3d(p.x, p.y, p.z);
  }
  centre /= static_cast<double>(nf);
  Eigen::MatrixXd fixed(size - nf, 3), start(nf, 3);
  for (Eigen::Index i = 0; i < size; ++i) {
    const Vec3f& p = positions[local[static_cast<std::size_t>(i)]];
    const Eigen::RowVector3d q = Eigen::RowVector3d(p.x, p.y, p.z) - centre.transpose();
    if (i < nf)
      start.row(i) = q;
    else
      fixed.row(i - nf) = q;
  }
  SparseMatrix system = energy.leftCols(nf);
  // A ridge far below the energy's scale: keeps the system definite where a
  // region's anchors reach only part of the stencil, pulling toward the
  // start, and changes nothing measurable elsewhere.
  const double ridge = 1e-9 * system.diagonal().mean();
  for (Eigen::Index i = 0; i < nf; ++i) system.coeffRef(i, i) += ridge;
  const Eigen::MatrixXd rhs = -(SparseMatrix(energy.rightCols(size - nf)) * fixed) + ridge * start;
  Eigen::SimplicialLDLT<SparseMatrix> solver(system);
  if (solver.info() != Eigen::Success) return false;
  const Eigen::MatrixXd solved = solver.solve(rhs);
  if (solver.info() != Eigen::Success || !solved.allFinite()) return false;
  for (Eigen::Index i = 0; i < nf; ++i)
    positions[local[static_cast<std::size_t>(i)]] = {static_cast<float>(solved(i, 0) + centre[0]),
                                                     static_cast<float>(solved(i, 1) + centre[1]),
                                                     static_cast<float>(solved(i, 2) + centre[2])};
  return true;
}

Eigen::Vector3d to_eigen(const Vec3f& p) { return {p.x, p.y, p.z}; }

// Known cells round a region, in cells: several times the reach of the
// energy's stencil, so that the fit sees the surface's curvature.
constexpr int band_cells(int continuity) { return 4 * continuity + 4; }
// Known cells within this many cells of an unknown one are held exactly.
constexpr int kRimCells = 1;
// The length, in cells, over which the known heights round a cap are fitted
// (their noise smoothed) for the curvature it continues.
constexpr double kSmoothingCells = 12;

// Observed triangles are data up to this much steeper (to a region's
// plane) than the surface at its rim, within the bounds below.
constexpr double kSteeperThanRimDeg = 10;
constexpr double kSteepestDataMinDeg = 45, kSteepestDataMaxDeg = 80;
constexpr double kPi = 3.14159265358979323846;

// Largest grid, in cells, a region may take (a cap is far smaller: the
// dragon's base at 0.35 mm is some 10^5 cells).
constexpr std::int64_t kMaxGridCells = std::int64_t{1} << 24;

// The height-field solve: the region is projected onto the plane of its
// area-weighted normal and sampled on a square grid of about its edge
// length; the observed triangles around it give known heights, the
// region's triangles mark the unknown cells, and the energy (Laplacian,
// continuity 1; its gradient, continuity 2) is the five-point one of a
// regular grid, exact where the mesh's combinatorial Laplacian is not.
// Each free vertex then takes the height interpolated at its position.
// Returns false (nothing moved) if the region is no height field over its
// plane (its triangles fold over one another) or has no known cell next to
// it.
bool solve_on_grid(const Local& region, int continuity, std::vector<std::int32_t>& slots,
                   std::vector<Vec3f>& positions) {
  const std::size_t nf = region.free_count;
  std::vector<std::uint8_t> is_free(region.vertices.size(), 0);
  std::fill(is_free.begin(), is_free.begin() + static_cast<std::ptrdiff_t>(nf), 1);
  const LocalIndex local_of(slots, region.vertices);
  const auto local = [&](std::uint32_t v) { return static_cast<std::uint32_t>(local_of(v)); };

  // The plane: the area-weighted normal of the triangles with a free vertex.
  Eigen::Vector3d normal = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
  double area_sum = 0, edge_sum = 0;
  std::size_t edges = 0;
  std::vector<std::array<std::uint32_t, 3>> tri_local;
  std::vector<std::uint8_t> tri_free;
  std::vector<Eigen::Vector3d> tri_cross;  // twice each triangle's area vector
  for (const auto& t : region.triangles) {
    const std::array<std::uint32_t, 3> l{local(t[0]), local(t[1]), local(t[2])};
    const bool has_free = is_free[l[0]] || is_free[l[1]] || is_free[l[2]];
    const Eigen::Vector3d a = to_eigen(positions[t[0]]), b = to_eigen(positions[t[1]]), c = to_eigen(positions[t[2]]);
    const Eigen::Vector3d cross = (b - a).cross(c - a);
    tri_local.push_back(l);
    tri_free.push_back(has_free);
    tri_cross.push_back(cross);
    if (!has_free) continue;
    normal += cross;
    area_sum += cross.norm();
    edge_sum += (b - a).norm() + (c - b).norm() + (a - c).norm();
    edges += 3;
  }
  if (edges == 0 || normal.norm() < 0.5 * area_sum) return false;  // far from flat: no plane to project on
  normal.normalize();
  for (std::size_t i = 0; i < nf; ++i) centre += to_eigen(positions[region.vertices[i]]);
  centre /= static_cast<double>(nf);
  const Eigen::Vector3d u = normal.unitOrthogonal(), v = normal.cross(u);
  const double spacing = edge_sum / static_cast<double>(edges);
  if (!(spacing > 0)) return false;

  // Plane coordinates (in cells) and heights of the region's vertices.
  const std::size_t count = region.vertices.size();
  std::vector<Eigen::Vector2d> uv(count);
  std::vector<double> height(count);
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (std::size_t i = 0; i < count; ++i) {
    const Eigen::Vector3d q = to_eigen(positions[region.vertices[i]]) - centre;
    uv[i] = {q.dot(u) / spacing, q.dot(v) / spacing};
    height[i] = q.dot(normal);
    if (i < nf) lo = lo.cwiseMin(uv[i]), hi = hi.cwiseMax(uv[i]);
  }
  // The grid covers the free vertices and a band of known cells round them.
  const int band = band_cells(continuity);
  const double x0 = std::floor(lo.x()) - band, y0 = std::floor(lo.y()) - band;
  const double width_d = std::ceil(hi.x()) + band - x0 + 1, rows_d = std::ceil(hi.y()) + band - y0 + 1;
  if (width_d * rows_d > static_cast<double>(kMaxGridCells)) return false;
  const int width = static_cast<int>(width_d), rows = static_cast<int>(rows_d);
  enum : std::uint8_t { kOut = 0, kKnown = 1, kUnknown = 2 };
  std::vector<std::uint8_t> cell(static_cast<std::size_t>(width) * rows, kOut);
  std::vector<double> value(cell.size(), 0.0);
  std::vector<double> known_distance(cell.size(), 1e300);  // |height| of the known triangle kept

  // The slope of the observed surface at the rim, to the plane: the median
  // over the observed triangles that touch a vertex of the region's own.
  std::vector<double> cosines(tri_local.size(), 1.0);
  std::vector<std::uint8_t> on_region(count, 0);
  for (std::size_t t = 0; t < tri_local.size(); ++t)
    if (tri_free[t])
      for (const std::uint32_t l : tri_local[t]) on_region[l] = 1;
  std::vector<double> rim_cosines;
  for (std::size_t t = 0; t < tri_local.size(); ++t) {
    const Eigen::Vector3d& cross = tri_cross[t];
    cosines[t] = cross.norm() > 0 ? cross.dot(normal) / cross.norm() : 0.0;
    const auto& l = tri_local[t];
    if (!tri_free[t] && (on_region[l[0]] || on_region[l[1]] || on_region[l[2]])) rim_cosines.push_back(cosines[t]);
  }
  // Observed triangles much steeper to the plane than the rim give no data:
  // a height field's derivatives blow up toward its horizon, and the fit
  // would follow them there instead of the surface near the rim.
  double rim_slope_deg = 0;
  if (!rim_cosines.empty()) {
    std::nth_element(rim_cosines.begin(), rim_cosines.begin() + static_cast<std::ptrdiff_t>(rim_cosines.size() / 2),
                     rim_cosines.end());
    rim_slope_deg = std::acos(std::clamp(rim_cosines[rim_cosines.size() / 2], -1.0, 1.0)) * 180 / kPi;
  }
  const double steepest_cos =
      std::cos(std::clamp(rim_slope_deg + kSteeperThanRimDeg, kSteepestDataMinDeg, kSteepestDataMaxDeg) * kPi / 180);

  // Rasterise: cell (i, j) has its centre at plane coordinates
  // (x0 + i, y0 + j). Known triangles facing away from the plane (the
  // surface beyond its horizon) give no data.
  double folded = 0, facing = 0;
  for (std::size_t t = 0; t < tri_local.size(); ++t) {
    const auto& l = tri_local[t];
    const Eigen::Vector2d a = uv[l[0]], b = uv[l[1]], c = uv[l[2]];
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (tri_free[t]) (area < 0 ? folded : facing) += std::abs(area);
    if (area <= 0) continue;
    const bool at_rim = on_region[l[0]] || on_region[l[1]] || on_region[l[2]];
    if (!tri_free[t] && !at_rim && cosines[t] < steepest_cos) continue;
    const int i0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}) - x0)));
    const int i1 = std::min(width - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}) - x0)));
    const int j0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}) - y0)));
    const int j1 = std::min(rows - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}) - y0)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d p(x0 + i, y0 + j);
        const double wa = ((b - p).x() * (c - p).y() - (b - p).y() * (c - p).x()) / area;
        const double wb = ((c - p).x() * (a - p).y() - (c - p).y() * (a - p).x()) / area;
        const double wc = 1 - wa - wb;
        if (wa < -1e-9 || wb < -1e-9 || wc < -1e-9) continue;
        const double h = wa * height[l[0]] + wb * height[l[1]] + wc * height[l[2]];
        const std::size_t k = static_cast<std::size_t>(j) * width + i;
        if (tri_free[t]) {
          if (cell[k] != kUnknown) value[k] = h;
          cell[k] = kUnknown;
        } else if (cell[k] != kUnknown && std::abs(h) < known_distance[k]) {
          cell[k] = kKnown;
          value[k] = h;
          known_distance[k] = std::abs(h);
        }
      }
  }
  // A region that folds over itself is no height field over this plane.
  if (folded > 0.05 * facing) return false;
  // Cells no triangle covered between covered ones (under a sliver's
  // shadow, between the centres of a steep step) become unknown: a gap in
  // the domain would free the energy there and let a spike through.
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::size_t> gaps;
    for (int j = 1; j < rows - 1; ++j)
      for (int i = 1; i < width - 1; ++i) {
        const std::size_t k = static_cast<std::size_t>(j) * width + i;
        if (cell[k] != kOut) continue;
        const int covered =
            (cell[k - 1] != kOut) + (cell[k + 1] != kOut) + (cell[k - width] != kOut) + (cell[k + width] != kOut);
        const bool next_to_unknown = cell[k - 1] == kUnknown || cell[k + 1] == kUnknown ||
                                     cell[k - width] == kUnknown || cell[k + width] == kUnknown;
        if (covered >= 3 && next_to_unknown) gaps.push_back(k);
      }
    for (const std::size_t k : gaps) {
      cell[k] = kUnknown;
      double sum = 0;
      int n = 0;
      for (const std::size_t m : {k - 1, k + 1, k - width, k + width})
        if (cell[m] != kOut) sum += value[m], ++n;
      value[k] = sum / n;
    }
  }

  // Unknown cells are the variables; the energy's terms are the Laplacians
  // (continuity 1) or their differences between neighbouring cells (2),
  // wherever the stencil lies in the domain and touches a variable.
  // Known cells next to an unknown one hold the rim where it is (the cap
  // starts exactly at the observed surface); the other known cells are
  // variables too, held to their heights by a soft weight, so that the
  // curvature the cap continues is fitted over the whole band rather than
  // read from three cells of marching-cubes noise.
  std::vector<std::uint8_t> rim(cell.size(), 0);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < width; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * width + i;
      if (cell[k] != kKnown) continue;
      for (int dj = -kRimCells; dj <= kRimCells && !rim[k]; ++dj)
        for (int di = -kRimCells; di <= kRimCells; ++di) {
          const int ni = i + di, nj = j + dj;
          if (ni >= 0 && nj >= 0 && ni < width && nj < rows &&
              cell[static_cast<std::size_t>(nj) * width + ni] == kUnknown) {
            rim[k] = 1;
            break;
          }
        }
    }
  std::vector<std::int32_t> variable(cell.size(), -1);
  std::int32_t variables = 0;
  bool any_unknown = false;
  for (std::size_t k = 0; k < cell.size(); ++k)
    if (cell[k] == kUnknown || (cell[k] == kKnown && !rim[k])) {
      variable[k] = variables++;
      any_unknown |= cell[k] == kUnknown;
    }
  // Nothing observed round it (or nothing to solve): no anchor.
  if (!any_unknown || std::count(cell.begin(), cell.end(), kKnown) == 0) return false;
  const auto laplacian_defined = [&](int i, int j) {
    if (i < 1 || j < 1 || i >= width - 1 || j >= rows - 1) return false;
    const std::size_t k = static_cast<std::size_t>(j) * width + i;
    return cell[k] != kOut && cell[k - 1] != kOut && cell[k + 1] != kOut && cell[k - width] != kOut &&
           cell[k + width] != kOut;
  };
  // One term: sum of coefficient * value over cells; known cells go to the
  // right-hand side.
  std::vector<Eigen::Triplet<double>> rows_a;
  std::vector<double> rhs_b;
  std::vector<std::pair<std::size_t, double>> term;
  const auto add_laplacian = [&](int i, int j, double sign) {
    const std::size_t k = static_cast<std::size_t>(j) * width + i;
    term.emplace_back(k, -4 * sign);
    term.emplace_back(k - 1, sign);
    term.emplace_back(k + 1, sign);
    term.emplace_back(k - width, sign);
    term.emplace_back(k + width, sign);
  };
  const auto commit = [&] {
    double b = 0;
    bool touches = false;
    for (const auto& [k, coefficient] : term) touches |= variable[k] >= 0;
    if (touches) {
      const auto row = static_cast<int>(rhs_b.size());
      for (const auto& [k, coefficient] : term) {
        if (variable[k] >= 0)
          rows_a.emplace_back(row, variable[k], coefficient);
        else
          b -= coefficient * value[k];
      }
      rhs_b.push_back(b);
    }
    term.clear();
  };
  for (int j = 1; j < rows - 1; ++j)
    for (int i = 1; i < width - 1; ++i) {
      if (!laplacian_defined(i, j)) continue;
      if (continuity == 1) {
        add_laplacian(i, j, 1);
        commit();
        continue;
      }
      for (const auto& [di, dj] : {std::pair{1, 0}, std::pair{0, 1}})
        if (laplacian_defined(i + di, j + dj)) {
          add_laplacian(i + di, j + dj, 1);
          add_laplacian(i, j, -1);
          commit();
        }
    }
  SparseMatrix a(static_cast<Eigen::Index>(rhs_b.size()), variables);
  a.setFromTriplets(rows_a.begin(), rows_a.end());  // duplicates (a cell in both stencils) are summed
  const Eigen::Map<const Eigen::VectorXd> b(rhs_b.data(), static_cast<Eigen::Index>(rhs_b.size()));
  SparseMatrix normal_matrix = SparseMatrix(a.transpose()) * a;
  Eigen::VectorXd rhs = a.transpose() * b;
  // A ridge toward the cut's heights, far below the energy's scale: keeps
  // cells no term reaches (a variable enclosed by cells outside the
  // domain) where they were.
  const double ridge = 1e-8 * std::max(1.0, normal_matrix.diagonal().mean());
  // The data weight: the energy of continuity c is a sum of squared
  // (c + 1)-th differences, so a weight of L^-2(c+1) balances it against
  // the data over L cells.
  const double data_weight = std::pow(kSmoothingCells, -2.0 * (continuity + 1));
  for (std::size_t k = 0; k < cell.size(); ++k)
    if (variable[k] >= 0) {
      const double w = cell[k] == kKnown ? data_weight : ridge;
      normal_matrix.coeffRef(variable[k], variable[k]) += w;
      rhs[variable[k]] += w * value[k];
    }
  Eigen::SimplicialLDLT<SparseMatrix> solver(normal_matrix);
  if (solver.info() != Eigen::Success) return false;
  const Eigen::VectorXd solved = solver.solve(rhs);
  if (solver.info() != Eigen::Success || !solved.allFinite()) return false;
  const std::vector<double> initial = value;
  for (std::size_t k = 0; k < cell.size(); ++k)
    if (variable[k] >= 0) value[k] = solved[variable[k]];

  // A cap cannot rise or sink further than its own radius on the plane (a
  // hemisphere); a solution that does has run away where the data around
  // it was too thin, and the region is left as it was.
  const double radius_cells = 0.5 * std::max(hi.x() - lo.x(), hi.y() - lo.y());
  for (std::size_t k = 0; k < cell.size(); ++k)
    if (cell[k] == kUnknown && std::abs(value[k] - initial[k]) > radius_cells * spacing) return false;

  // Each free vertex: its new height, bilinear in the cells round it (those
  // in the domain, renormalised).
  for (std::size_t f = 0; f < nf; ++f) {
    const double gx = uv[f].x() - x0, gy = uv[f].y() - y0;
    const int i = static_cast<int>(std::floor(gx)), j = static_cast<int>(std::floor(gy));
    const double fx = gx - i, fy = gy - j;
    double sum = 0, weight = 0;
    for (int corner = 0; corner < 4; ++corner) {
      const int ci = i + (corner & 1), cj = j + (corner >> 1);
      if (ci < 0 || cj < 0 || ci >= width || cj >= rows) continue;
      const std::size_t k = static_cast<std::size_t>(cj) * width + ci;
      if (cell[k] == kOut) continue;
      const double w = ((corner & 1) ? fx : 1 - fx) * ((corner >> 1) ? fy : 1 - fy);
      sum += w * value[k];
      weight += w;
    }
    if (weight <= 1e-6) continue;
    const Eigen::Vector3d p = to_eigen(positions[region.vertices[f]]) + (sum / weight - height[f]) * normal;
    positions[region.vertices[f]] = {static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])};
  }
  return true;
}

}  // namespace

FairResult fair_vertices(const Mesh& mesh, std::span<const std::uint8_t> free, const FairOptions& opts) {
  const std::size_t n = mesh.positions.size();
  if (free.size() != n)
    throw InputError("fair_vertices: " + std::to_string(free.size()) + " free flags for " + std::to_string(n) +
                     " vertices");
  if (opts.continuity != 1 && opts.continuity != 2)
    throw InputError("fair_vertices: continuity " + std::to_string(opts.continuity) + " is not 1 or 2");
  if (opts.threads < 0) throw InputError("fair_vertices: threads must be >= 0");
  for (const auto& t : mesh.triangles)
    for (const std::uint32_t v : t)
      if (v >= n) throw InputError("fair_vertices: vertex index " + std::to_string(v) + " out of range");

  FairResult result;
  result.positions = mesh.positions;
  result.region.assign(n, -1);

  // Each region is solved with the fixed vertices within kBandRings edges
  // of it (its known heights); neighbour and triangle lists are needed for
  // the vertices one ring short of that.
  const int band_rings = band_cells(opts.continuity) + 2;
  std::vector<std::uint8_t> needed(free.begin(), free.end());
  for (int ring = 1; ring < band_rings; ++ring) {
    std::vector<std::uint8_t> grown = needed;
    for (const auto& t : mesh.triangles)
      if (needed[t[0]] || needed[t[1]] || needed[t[2]]) grown[t[0]] = grown[t[1]] = grown[t[2]] = 1;
    needed.swap(grown);
  }
  const Adjacency incident = triangles_around(mesh, needed);
  const Adjacency adj = neighbours_from(mesh, incident);

  // Regions: free vertices joined by edges, numbered by their smallest vertex.
  DisjointSets sets(n);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      if (free[t[k]] && free[t[(k + 1) % 3]]) sets.unite(t[k], t[(k + 1) % 3]);
  std::vector<std::vector<std::uint32_t>> regions;
  {
    std::vector<std::int32_t> id_of_root(n, -1);
    for (std::uint32_t v = 0; v < n; ++v) {
      if (!free[v]) continue;
      std::int32_t& id = id_of_root[sets.find(v)];
      if (id < 0) {
        id = static_cast<std::int32_t>(regions.size());
        regions.emplace_back();
      }
      regions[static_cast<std::size_t>(id)].push_back(v);
      result.region[v] = id;
    }
  }
  result.regions = regions.size();

  enum : std::uint8_t { kUnanchored = 0, kOnGrid = 1, kOnMesh = 2 };
  std::vector<std::uint8_t> how(regions.size(), kUnanchored);
  tbb::task_arena arena(arena_threads(opts.threads));
  // Largest regions first, one per task, so that the big solves start
  // together and the small ones fill in round them.
  std::vector<std::size_t> order(regions.size());
  for (std::size_t r = 0; r < order.size(); ++r) order[r] = r;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return regions[a].size() > regions[b].size(); });
  tbb::enumerable_thread_specific<std::vector<std::int32_t>> slots(n, -1);
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, order.size(), 1),
        [&](const tbb::blocked_range<std::size_t>& range) {
          for (std::size_t position = range.begin(); position < range.end(); ++position) {
            const std::size_t r = order[position];
            // The region and its fixed vertices ring by ring, breadth first. A
            // free vertex of another region is left out (its neighbours' rows lose
            // it), so that each solve reads only positions no other solve writes:
            // the regions' free vertices are disjoint, fixed ones are only read.
            Local local{.vertices = regions[r], .free_count = regions[r].size(), .near_count = 0, .triangles = {}};
            std::vector<std::uint32_t> frontier = local.vertices, seen = local.vertices;
            std::sort(seen.begin(), seen.end());
            for (int ring = 0; ring < band_rings; ++ring) {
              std::vector<std::uint32_t> next;
              for (const std::uint32_t v : frontier)
                for (const std::uint32_t w : adj.of(v))
                  if (!free[w]) next.push_back(w);
              std::sort(next.begin(), next.end());
              next.erase(std::unique(next.begin(), next.end()), next.end());
              std::vector<std::uint32_t> fresh;
              std::set_difference(next.begin(), next.end(), seen.begin(), seen.end(), std::back_inserter(fresh));
              std::vector<std::uint32_t> merged;
              std::merge(seen.begin(), seen.end(), fresh.begin(), fresh.end(), std::back_inserter(merged));
              seen.swap(merged);
              local.vertices.insert(local.vertices.end(), fresh.begin(), fresh.end());
              frontier.swap(fresh);
              if (ring == 1) local.near_count = local.vertices.size();
            }
            std::vector<std::uint32_t> triangles;
            for (const std::uint32_t v : local.vertices)
              if (needed[v])
                for (const std::uint32_t t : incident.of(v)) triangles.push_back(t);
            std::sort(triangles.begin(), triangles.end());
            triangles.erase(std::unique(triangles.begin(), triangles.end()), triangles.end());
            for (const std::uint32_t t : triangles) {
              const auto& tri = mesh.triangles[t];
              if (std::all_of(tri.begin(), tri.end(),
                              [&](std::uint32_t v) { return std::binary_search(seen.begin(), seen.end(), v); }))
                local.triangles.push_back(tri);
            }
            std::vector<std::int32_t>& my_slots = slots.local();
            if (solve_on_grid(local, opts.continuity, my_slots, result.positions))
              how[r] = kOnGrid;
            else if (solve_on_mesh(adj, local, my_slots, result.positions))
              how[r] = kOnMesh;
          }
        },
        tbb::simple_partitioner{});
  });
  result.mesh_regions = static_cast<std::size_t>(std::count(how.begin(), how.end(), kOnMesh));
  result.unanchored_regions = static_cast<std::size_t>(std::count(how.begin(), how.end(), kUnanchored));
  return result;
}

}  // namespace holefill::mesh
