// Fairing of free regions of a mesh by a sparse solve (mesh.h).
#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_arena.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

#include "core/parallel.h"
#include "mesh/detail/fair_grid.h"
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

using detail::HeightGrid;
using detail::Variables;

// Known cells within kRimCells of an unknown one hold the rim where it is
// (the cap starts exactly at the observed surface): 1 for those, 0 for
// every other cell.
std::vector<std::uint8_t> mark_rim(const HeightGrid& grid) {
  const auto& cell = grid.cell;
  const int width = grid.width, rows = grid.rows;
  std::vector<std::uint8_t> rim(cell.size(), 0);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < width; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * width + i;
      if (cell[k] != HeightGrid::kKnown) continue;
      for (int dj = -kRimCells; dj <= kRimCells && !rim[k]; ++dj)
        for (int di = -kRimCells; di <= kRimCells; ++di) {
          const int ni = i + di, nj = j + dj;
          if (ni >= 0 && nj >= 0 && ni < width && nj < rows &&
              cell[static_cast<std::size_t>(nj) * width + ni] == HeightGrid::kUnknown) {
            rim[k] = 1;
            break;
          }
        }
    }
  return rim;
}

// The energy as least squares, |a x - b|^2 over the variables x: one row
// per term, the Laplacians (continuity 1) or their differences between
// neighbouring cells (2), wherever the stencil lies in the domain and
// touches a variable; the cells that are no variable go to b.
struct EnergyTerms {
  SparseMatrix a;
  std::vector<double> b;
};

EnergyTerms energy_terms(const HeightGrid& grid, const Variables& variables, int continuity) {
  const auto& cell = grid.cell;
  const auto& value = grid.value;
  const auto& variable = variables.of_cell;
  const int width = grid.width, rows = grid.rows;
  const auto laplacian_defined = [&](int i, int j) {
    if (i < 1 || j < 1 || i >= width - 1 || j >= rows - 1) return false;
    const std::size_t k = static_cast<std::size_t>(j) * width + i;
    return cell[k] != HeightGrid::kOut && cell[k - 1] != HeightGrid::kOut && cell[k + 1] != HeightGrid::kOut &&
           cell[k - width] != HeightGrid::kOut && cell[k + width] != HeightGrid::kOut;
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
  EnergyTerms terms{SparseMatrix(static_cast<Eigen::Index>(rhs_b.size()), variables.count), std::move(rhs_b)};
  terms.a.setFromTriplets(rows_a.begin(), rows_a.end());  // duplicates (a cell in both stencils) are summed
  return terms;
}

}  // namespace

namespace detail {

void fill_gaps(HeightGrid& grid) {
  auto& cell = grid.cell;
  auto& value = grid.value;
  const int width = grid.width, rows = grid.rows;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::size_t> gaps;
    for (int j = 1; j < rows - 1; ++j)
      for (int i = 1; i < width - 1; ++i) {
        const std::size_t k = static_cast<std::size_t>(j) * width + i;
        if (cell[k] != HeightGrid::kOut) continue;
        const int covered = (cell[k - 1] != HeightGrid::kOut) + (cell[k + 1] != HeightGrid::kOut) +
                            (cell[k - width] != HeightGrid::kOut) + (cell[k + width] != HeightGrid::kOut);
        const bool next_to_unknown = cell[k - 1] == HeightGrid::kUnknown || cell[k + 1] == HeightGrid::kUnknown ||
                                     cell[k - width] == HeightGrid::kUnknown || cell[k + width] == HeightGrid::kUnknown;
        if (covered >= 3 && next_to_unknown) gaps.push_back(k);
      }
    for (const std::size_t k : gaps) {
      cell[k] = HeightGrid::kUnknown;
      double sum = 0;
      int n = 0;
      for (const std::size_t m : {k - 1, k + 1, k - width, k + width})
        if (cell[m] != HeightGrid::kOut) sum += value[m], ++n;
      value[k] = sum / n;
    }
  }
}

// The known cells that are no rim are variables too, so that the
// curvature the cap continues is fitted over the whole band rather than
// read from three cells of marching-cubes noise.
std::optional<Variables> number_variables(const HeightGrid& grid) {
  const auto& cell = grid.cell;
  const std::vector<std::uint8_t> rim = mark_rim(grid);
  Variables variables;
  variables.of_cell.assign(cell.size(), -1);
  bool any_unknown = false;
  for (std::size_t k = 0; k < cell.size(); ++k)
    if (cell[k] == HeightGrid::kUnknown || (cell[k] == HeightGrid::kKnown && !rim[k])) {
      variables.of_cell[k] = variables.count++;
      any_unknown |= cell[k] == HeightGrid::kUnknown;
    }
  // Nothing observed round it (or nothing to solve): no anchor.
  if (!any_unknown || std::count(cell.begin(), cell.end(), HeightGrid::kKnown) == 0) return std::nullopt;
  return variables;
}

bool solve_heights(HeightGrid& grid, const Variables& variables, int continuity, double max_change) {
  const auto& cell = grid.cell;
  auto& value = grid.value;
  const auto& variable = variables.of_cell;
  const EnergyTerms terms = energy_terms(grid, variables, continuity);
  const SparseMatrix& a = terms.a;
  const Eigen::Map<const Eigen::VectorXd> b(terms.b.data(), static_cast<Eigen::Index>(terms.b.size()));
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
      const double w = cell[k] == HeightGrid::kKnown ? data_weight : ridge;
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
  for (std::size_t k = 0; k < cell.size(); ++k)
    if (cell[k] == HeightGrid::kUnknown && std::abs(value[k] - initial[k]) > max_change) return false;
  return true;
}

}  // namespace detail

namespace {

// The region's triangles in local vertex numbers (Local::vertices), in
// order, with whether each has a free vertex and twice its area vector.
struct RegionTriangles {
  std::vector<std::array<std::uint32_t, 3>> local;
  std::vector<std::uint8_t> has_free;
  std::vector<Eigen::Vector3d> cross;
};

RegionTriangles region_triangles(const Local& region, std::vector<std::int32_t>& slots,
                                 const std::vector<Vec3f>& positions) {
  std::vector<std::uint8_t> is_free(region.vertices.size(), 0);
  std::fill(is_free.begin(), is_free.begin() + static_cast<std::ptrdiff_t>(region.free_count), 1);
  const LocalIndex local_of(slots, region.vertices);
  const auto local = [&](std::uint32_t v) { return static_cast<std::uint32_t>(local_of(v)); };
  RegionTriangles triangles;
  for (const auto& t : region.triangles) {
    const std::array<std::uint32_t, 3> l{local(t[0]), local(t[1]), local(t[2])};
    const Eigen::Vector3d a = to_eigen(positions[t[0]]), b = to_eigen(positions[t[1]]), c = to_eigen(positions[t[2]]);
    triangles.local.push_back(l);
    triangles.has_free.push_back(is_free[l[0]] || is_free[l[1]] || is_free[l[2]]);
    triangles.cross.push_back((b - a).cross(c - a));
  }
  return triangles;
}

// The plane the region is projected on, with unit axes u, v in it.
struct Plane {
  Eigen::Vector3d normal, centre, u, v;  // centre: the mean of the free vertices
  double spacing = 0;                    // the grid's cell: the mean edge length of the triangles with a free vertex
};

// The plane: the area-weighted normal of the triangles with a free vertex.
// Nothing if there is none, if the region is far from flat (the normals'
// sum shorter than half their lengths' sum: no plane to project on) or if
// its edges have no length.
std::optional<Plane> fit_plane(const Local& region, const RegionTriangles& triangles,
                               const std::vector<Vec3f>& positions) {
  Plane plane;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
  double area_sum = 0, edge_sum = 0;
  std::size_t edges = 0;
  for (std::size_t i = 0; i < region.triangles.size(); ++i) {
    if (!triangles.has_free[i]) continue;
    const auto& t = region.triangles[i];
    const Eigen::Vector3d a = to_eigen(positions[t[0]]), b = to_eigen(positions[t[1]]), c = to_eigen(positions[t[2]]);
    const Eigen::Vector3d& cross = triangles.cross[i];
    normal += cross;
    area_sum += cross.norm();
    edge_sum += (b - a).norm() + (c - b).norm() + (a - c).norm();
    edges += 3;
  }
  if (edges == 0 || normal.norm() < 0.5 * area_sum) return std::nullopt;
  normal.normalize();
  for (std::size_t i = 0; i < region.free_count; ++i) centre += to_eigen(positions[region.vertices[i]]);
  centre /= static_cast<double>(region.free_count);
  plane.normal = normal;
  plane.centre = centre;
  plane.u = normal.unitOrthogonal();
  plane.v = normal.cross(plane.u);
  plane.spacing = edge_sum / static_cast<double>(edges);
  if (!(plane.spacing > 0)) return std::nullopt;
  return plane;
}

// The region's vertices on the plane: coordinates in cells and heights
// (per local vertex), and the box of the free vertices' coordinates.
struct Projection {
  std::vector<Eigen::Vector2d> uv;
  std::vector<double> height;
  Eigen::Vector2d lo{1e300, 1e300}, hi{-1e300, -1e300};
};

Projection project_onto_plane(const Local& region, const Plane& plane, const std::vector<Vec3f>& positions) {
  const std::size_t count = region.vertices.size();
  Projection projection;
  projection.uv.resize(count);
  projection.height.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    const Eigen::Vector3d q = to_eigen(positions[region.vertices[i]]) - plane.centre;
    projection.uv[i] = {q.dot(plane.u) / plane.spacing, q.dot(plane.v) / plane.spacing};
    projection.height[i] = q.dot(plane.normal);
    if (i < region.free_count)
      projection.lo = projection.lo.cwiseMin(projection.uv[i]),
      projection.hi = projection.hi.cwiseMax(projection.uv[i]);
  }
  return projection;
}

// The grid, all kOut: it covers the free vertices and a band of
// band_cells(continuity) cells round them. Nothing if that is more than
// kMaxGridCells.
std::optional<HeightGrid> empty_grid(const Projection& projection, int continuity) {
  const int band = band_cells(continuity);
  const Eigen::Vector2d& lo = projection.lo;
  const Eigen::Vector2d& hi = projection.hi;
  HeightGrid grid;
  grid.x0 = std::floor(lo.x()) - band;
  grid.y0 = std::floor(lo.y()) - band;
  const double width_d = std::ceil(hi.x()) + band - grid.x0 + 1, rows_d = std::ceil(hi.y()) + band - grid.y0 + 1;
  if (width_d * rows_d > static_cast<double>(kMaxGridCells)) return std::nullopt;
  grid.width = static_cast<int>(width_d);
  grid.rows = static_cast<int>(rows_d);
  grid.cell.assign(static_cast<std::size_t>(grid.width) * grid.rows, HeightGrid::kOut);
  grid.value.assign(grid.cell.size(), 0.0);
  grid.known_distance.assign(grid.cell.size(), 1e300);
  return grid;
}

// Which observed triangles give data: per triangle the cosine of its
// normal to the plane's, per local vertex whether it is on the region (a
// vertex of a triangle with a free vertex), and the cosine below which an
// observed triangle away from the rim gives none.
struct DataSlope {
  std::vector<double> cosines;
  std::vector<std::uint8_t> on_region;
  double steepest_cos = 0;
};

// The slope of the observed surface at the rim, to the plane: the median
// over the observed triangles that touch a vertex of the region's own.
// Observed triangles much steeper to the plane than the rim give no data:
// a height field's derivatives blow up toward its horizon, and the fit
// would follow them there instead of the surface near the rim.
DataSlope data_slope(const RegionTriangles& triangles, const Eigen::Vector3d& normal, std::size_t count) {
  DataSlope slope;
  const auto& tri_local = triangles.local;
  const auto& tri_free = triangles.has_free;
  slope.cosines.assign(tri_local.size(), 1.0);
  slope.on_region.assign(count, 0);
  auto& cosines = slope.cosines;
  auto& on_region = slope.on_region;
  for (std::size_t t = 0; t < tri_local.size(); ++t)
    if (tri_free[t])
      for (const std::uint32_t l : tri_local[t]) on_region[l] = 1;
  std::vector<double> rim_cosines;
  for (std::size_t t = 0; t < tri_local.size(); ++t) {
    const Eigen::Vector3d& cross = triangles.cross[t];
    cosines[t] = cross.norm() > 0 ? cross.dot(normal) / cross.norm() : 0.0;
    const auto& l = tri_local[t];
    if (!tri_free[t] && (on_region[l[0]] || on_region[l[1]] || on_region[l[2]])) rim_cosines.push_back(cosines[t]);
  }
  double rim_slope_deg = 0;
  if (!rim_cosines.empty()) {
    std::nth_element(rim_cosines.begin(), rim_cosines.begin() + static_cast<std::ptrdiff_t>(rim_cosines.size() / 2),
                     rim_cosines.end());
    rim_slope_deg = std::acos(std::clamp(rim_cosines[rim_cosines.size() / 2], -1.0, 1.0)) * 180 / kPi;
  }
  slope.steepest_cos =
      std::cos(std::clamp(rim_slope_deg + kSteeperThanRimDeg, kSteepestDataMinDeg, kSteepestDataMaxDeg) * kPi / 180);
  return slope;
}

// Rasterise: each cell whose centre a triangle facing the plane covers
// takes its height there, kUnknown for the region's triangles (the first
// such one keeps its height), kKnown for an observed one that gives data
// (the one nearest the plane). Known triangles facing away from the plane
// (the surface beyond its horizon) give no data. False if the region
// folds over itself (no height field over this plane).
bool rasterise(HeightGrid& grid, const RegionTriangles& triangles, const Projection& projection,
               const DataSlope& slope) {
  const auto& tri_local = triangles.local;
  const auto& tri_free = triangles.has_free;
  const auto& uv = projection.uv;
  const auto& height = projection.height;
  const auto& on_region = slope.on_region;
  const double x0 = grid.x0, y0 = grid.y0;
  const int width = grid.width, rows = grid.rows;
  double folded = 0, facing = 0;
  for (std::size_t t = 0; t < tri_local.size(); ++t) {
    const auto& l = tri_local[t];
    const Eigen::Vector2d a = uv[l[0]], b = uv[l[1]], c = uv[l[2]];
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (tri_free[t]) (area < 0 ? folded : facing) += std::abs(area);
    if (area <= 0) continue;
    const bool at_rim = on_region[l[0]] || on_region[l[1]] || on_region[l[2]];
    if (!tri_free[t] && !at_rim && slope.cosines[t] < slope.steepest_cos) continue;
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
          if (grid.cell[k] != HeightGrid::kUnknown) grid.value[k] = h;
          grid.cell[k] = HeightGrid::kUnknown;
        } else if (grid.cell[k] != HeightGrid::kUnknown && std::abs(h) < grid.known_distance[k]) {
          grid.cell[k] = HeightGrid::kKnown;
          grid.value[k] = h;
          grid.known_distance[k] = std::abs(h);
        }
      }
  }
  return !(folded > 0.05 * facing);
}

// A cap cannot rise or sink further than its own radius on the plane (a
// hemisphere); a solution that does has run away where the data around
// it was too thin.
double largest_change(const Projection& projection, double spacing) {
  const double radius_cells =
      0.5 * std::max(projection.hi.x() - projection.lo.x(), projection.hi.y() - projection.lo.y());
  return radius_cells * spacing;
}

// Each free vertex: its new height, bilinear in the cells round it (those
// in the domain, renormalised), moving it along the plane's normal; a
// vertex with no such cell (weight at most 1e-6) stays.
void move_free_vertices(const Local& region, const HeightGrid& grid, const Projection& projection, const Plane& plane,
                        std::vector<Vec3f>& positions) {
  for (std::size_t f = 0; f < region.free_count; ++f) {
    const double gx = projection.uv[f].x() - grid.x0, gy = projection.uv[f].y() - grid.y0;
    const int i = static_cast<int>(std::floor(gx)), j = static_cast<int>(std::floor(gy));
    const double fx = gx - i, fy = gy - j;
    double sum = 0, weight = 0;
    for (int corner = 0; corner < 4; ++corner) {
      const int ci = i + (corner & 1), cj = j + (corner >> 1);
      if (ci < 0 || cj < 0 || ci >= grid.width || cj >= grid.rows) continue;
      const std::size_t k = static_cast<std::size_t>(cj) * grid.width + ci;
      if (grid.cell[k] == HeightGrid::kOut) continue;
      const double w = ((corner & 1) ? fx : 1 - fx) * ((corner >> 1) ? fy : 1 - fy);
      sum += w * grid.value[k];
      weight += w;
    }
    if (weight <= 1e-6) continue;
    const Eigen::Vector3d p =
        to_eigen(positions[region.vertices[f]]) + (sum / weight - projection.height[f]) * plane.normal;
    positions[region.vertices[f]] = {static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])};
  }
}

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
  const RegionTriangles triangles = region_triangles(region, slots, positions);
  const std::optional<Plane> plane = fit_plane(region, triangles, positions);
  if (!plane) return false;
  const Projection projection = project_onto_plane(region, *plane, positions);
  std::optional<HeightGrid> grid = empty_grid(projection, continuity);
  if (!grid) return false;
  const DataSlope slope = data_slope(triangles, plane->normal, region.vertices.size());
  if (!rasterise(*grid, triangles, projection, slope)) return false;
  detail::fill_gaps(*grid);
  const std::optional<Variables> variables = detail::number_variables(*grid);
  if (!variables) return false;
  if (!detail::solve_heights(*grid, *variables, continuity, largest_change(projection, plane->spacing))) return false;
  move_free_vertices(region, *grid, projection, *plane, positions);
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
  // Largest regions first, so that the big solves start together.
  std::vector<std::size_t> order(regions.size());
  for (std::size_t r = 0; r < order.size(); ++r) order[r] = r;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return regions[a].size() > regions[b].size(); });
  tbb::enumerable_thread_specific<std::vector<std::int32_t>> slots(n, -1);
  for_each_in_order(arena, order.size(), [&](std::size_t position) {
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
  });
  result.mesh_regions = static_cast<std::size_t>(std::count(how.begin(), how.end(), kOnMesh));
  result.unanchored_regions = static_cast<std::size_t>(std::count(how.begin(), how.end(), kUnanchored));
  return result;
}

}  // namespace holefill::mesh
