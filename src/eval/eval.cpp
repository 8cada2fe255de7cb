#include "eval/eval.h"
#include "core/geometry.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace holefill::eval {
namespace {

// A uniform grid over a bounding box, items stored per cell in CSR form.
class CellGrid {
 public:
  // Boxes of items (min, max corners); the cell size is chosen so that the
  // grid stays below ~8 M cells.
  CellGrid(Vec3f lo, Vec3f hi, float cell) : lo_(lo) {
    const Vec3f size = hi - lo;
    const double cells = double(size.x / cell + 1) * (size.y / cell + 1) * (size.z / cell + 1);
    if (cells > 8e6) cell *= static_cast<float>(std::cbrt(cells / 8e6));
    cell_ = cell;
    for (int a = 0; a < 3; ++a) dims_[a] = std::max(1, static_cast<int>(size[a] / cell_) + 1);
    offsets_.assign(static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2] + 1, 0);
  }

  float cell() const { return cell_; }
  int dim(int axis) const { return dims_[axis]; }
  int coord(float v, int axis) const {
    return std::clamp(static_cast<int>((v - lo_[axis]) / cell_), 0, dims_[axis] - 1);
  }
  std::size_t index(int x, int y, int z) const { return (static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0] + x; }

  // Two passes over the items: count, then fill. visit(i, fn) calls fn(cell)
  // for every cell item i covers.
  template <class Visit>
  void build(std::size_t items, Visit visit) {
    for (std::size_t i = 0; i < items; ++i) visit(i, [&](std::size_t c) { ++offsets_[c + 1]; });
    for (std::size_t c = 1; c < offsets_.size(); ++c) offsets_[c] += offsets_[c - 1];
    entries_.resize(offsets_.back());
    std::vector<std::uint32_t> fill(offsets_.begin(), offsets_.end() - 1);
    for (std::size_t i = 0; i < items; ++i)
      visit(i, [&](std::size_t c) { entries_[fill[c]++] = static_cast<std::uint32_t>(i); });
  }

  std::span<const std::uint32_t> items(std::size_t cell) const {
    return {entries_.data() + offsets_[cell], entries_.data() + offsets_[cell + 1]};
  }

 private:
  Vec3f lo_;
  float cell_;
  int dims_[3];
  std::vector<std::uint32_t> offsets_;
  std::vector<std::uint32_t> entries_;
};

double triangle_area(Vec3f a, Vec3f b, Vec3f c) { return 0.5 * norm(cross(b - a, c - a)); }

}  // namespace

PointToMesh point_to_mesh(std::span<const Vec3f> points, const Mesh& mesh, double max_search_m) {
  PointToMesh result;
  result.points = points.size();
  if (points.empty()) return result;
  std::vector<float> dist(points.size(), static_cast<float>(max_search_m));
  if (!mesh.triangles.empty()) {
    const std::array<Vec3f, 2> box = bounding_box(mesh.positions);
    const Vec3f lo = box[0], hi = box[1];  // not a structured binding: clang 14 cannot capture one
    double edge_sum = 0;
    for (const auto& t : mesh.triangles) edge_sum += norm(mesh.positions[t[1]] - mesh.positions[t[0]]);
    const float cell = std::max(1e-6f, static_cast<float>(2.0 * edge_sum / mesh.triangles.size()));
    CellGrid grid(lo, hi, cell);
    grid.build(mesh.triangles.size(), [&](std::size_t i, auto&& add) {
      const auto& t = mesh.triangles[i];
      int c0[3], c1[3];
      for (int a = 0; a < 3; ++a) {
        const float v0 = mesh.positions[t[0]][a], v1 = mesh.positions[t[1]][a], v2 = mesh.positions[t[2]][a];
        c0[a] = grid.coord(std::min({v0, v1, v2}), a);
        c1[a] = grid.coord(std::max({v0, v1, v2}), a);
      }
      for (int z = c0[2]; z <= c1[2]; ++z)
        for (int y = c0[1]; y <= c1[1]; ++y)
          for (int x = c0[0]; x <= c1[0]; ++x) add(grid.index(x, y, z));
    });
    const int max_shell = static_cast<int>(std::ceil(max_search_m / grid.cell())) + 1;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 1024), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        const Vec3f p = points[i];
        // p may lie outside the grid: shells start from its clamped cell,
        // and the distance bound below accounts for the offset.
        const int cx = grid.coord(p.x, 0), cy = grid.coord(p.y, 1), cz = grid.coord(p.z, 2);
        float best2 = std::numeric_limits<float>::max();
        const float outside = std::max({lo.x - p.x, p.x - hi.x, lo.y - p.y, p.y - hi.y, lo.z - p.z, p.z - hi.z, 0.0f});
        for (int k = 0; k <= max_shell; ++k) {
          for (int z = cz - k; z <= cz + k; ++z) {
            if (z < 0 || z >= grid.dim(2)) continue;
            for (int y = cy - k; y <= cy + k; ++y) {
              if (y < 0 || y >= grid.dim(1)) continue;
              const bool face = z == cz - k || z == cz + k || y == cy - k || y == cy + k;
              for (int x = cx - k; x <= cx + k; x += (face ? 1 : 2 * k)) {
                if (x >= 0 && x < grid.dim(0))
                  for (const std::uint32_t t : grid.items(grid.index(x, y, z))) {
                    const auto& tri = mesh.triangles[t];
                    best2 =
                        std::min(best2, squared_distance_to_triangle(p, mesh.positions[tri[0]], mesh.positions[tri[1]],
                                                                     mesh.positions[tri[2]]));
                  }
                if (k == 0) break;
              }
            }
          }
          // Every triangle not yet seen is at least k cells (plus the
          // distance of p outside the grid) away.
          const float reach = k * grid.cell() + outside;
          if (best2 <= reach * reach) break;
        }
        dist[i] = std::min(static_cast<float>(max_search_m), std::sqrt(best2));
      }
    });
  }
  double sum = 0;
  for (const float d : dist) sum += d;
  result.mean_m = sum / dist.size();
  auto percentile = [&](double q) {
    const std::size_t k =
        std::min(dist.size() - 1, static_cast<std::size_t>(std::llround(q * static_cast<double>(dist.size() - 1))));
    std::nth_element(dist.begin(), dist.begin() + static_cast<std::ptrdiff_t>(k), dist.end());
    return static_cast<double>(dist[k]);
  };
  result.p90_m = percentile(0.90);
  result.p99_m = percentile(0.99);
  result.max_m = *std::max_element(dist.begin(), dist.end());
  return result;
}

InventedSurface invented_surface(const Mesh& mesh, std::span<const Vec3f> points, double threshold_m) {
  InventedSurface result;
  if (mesh.triangles.empty()) return result;
  const float threshold = static_cast<float>(threshold_m);
  const std::array<Vec3f, 2> box = bounding_box(points);
  const Vec3f lo = box[0], hi = box[1];  // not a structured binding: clang 14 cannot capture one
  // Cells as large as the threshold: a point within threshold of a sample is
  // in the sample's cell or one of its 26 neighbours.
  CellGrid grid(lo, hi, threshold);
  const float cell = grid.cell();
  grid.build(points.size(), [&](std::size_t i, auto&& add) {
    add(grid.index(grid.coord(points[i].x, 0), grid.coord(points[i].y, 1), grid.coord(points[i].z, 2)));
  });
  auto near_a_point = [&](Vec3f q) {
    for (int a = 0; a < 3; ++a)
      if (q[a] < lo[a] - threshold || q[a] > hi[a] + threshold) return false;
    const int cx = grid.coord(q.x, 0), cy = grid.coord(q.y, 1), cz = grid.coord(q.z, 2);
    const int reach = static_cast<int>(std::ceil(threshold / cell));
    for (int z = std::max(0, cz - reach); z <= std::min(grid.dim(2) - 1, cz + reach); ++z)
      for (int y = std::max(0, cy - reach); y <= std::min(grid.dim(1) - 1, cy + reach); ++y)
        for (int x = std::max(0, cx - reach); x <= std::min(grid.dim(0) - 1, cx + reach); ++x)
          for (const std::uint32_t i : grid.items(grid.index(x, y, z))) {
            const Vec3f d = points[i] - q;
            if (dot(d, d) <= threshold * threshold) return true;
          }
    return false;
  };
  struct Sums {
    double area = 0, invented = 0;
  };
  const float max_edge = threshold / 4;
  // Deterministic: the same ranges joined in the same order whatever the
  // threads do, so the sums do not change from run to run.
  const Sums sums = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, mesh.triangles.size(), 256), Sums{},
      [&](const auto& range, Sums s) {
        for (std::size_t t = range.begin(); t != range.end(); ++t) {
          const Vec3f a = mesh.positions[mesh.triangles[t][0]];
          const Vec3f b = mesh.positions[mesh.triangles[t][1]];
          const Vec3f c = mesh.positions[mesh.triangles[t][2]];
          const double area = triangle_area(a, b, c);
          s.area += area;
          // n x n sub-triangles of equal area, each sampled at its centroid.
          const float longest = std::max({norm(b - a), norm(c - b), norm(a - c)});
          const int n = std::clamp(static_cast<int>(std::ceil(longest / max_edge)), 1, 64);
          int far = 0;
          for (int i = 0; i < n; ++i)
            for (int j = 0; j < n - i; ++j) {
              for (int up = 0; up < 2; ++up) {
                if (up && j == n - i - 1) continue;
                // Barycentric centroid of the sub-triangle (i, j) or its upside-down twin.
                const float u = (up ? (3 * i + 2) : (3 * i + 1)) / (3.0f * n);
                const float v = (up ? (3 * j + 2) : (3 * j + 1)) / (3.0f * n);
                if (!near_a_point(a + (b - a) * u + (c - a) * v)) ++far;
              }
            }
          s.invented += area * far / (static_cast<double>(n) * n);
        }
        return s;
      },
      [](Sums x, const Sums& y) {
        x.area += y.area;
        x.invented += y.invented;
        return x;
      });
  result.area_m2 = sums.area;
  result.invented_m2 = sums.invented;
  result.fraction = sums.area > 0 ? sums.invented / sums.area : 0;
  return result;
}

std::vector<float> vertex_distance_to_points(const Mesh& mesh, std::span<const Vec3f> points, double max_m) {
  const float cap = static_cast<float>(max_m);
  std::vector<float> dist(mesh.vertex_count(), cap);
  if (points.empty() || mesh.positions.empty()) return dist;
  const std::array<Vec3f, 2> box = bounding_box(points);
  const Vec3f lo = box[0], hi = box[1];
  // Cells as large as the cap: every point within the cap of a vertex lies
  // in the cells within `reach` of the vertex's (clamped) cell.
  CellGrid grid(lo, hi, cap);
  const float cell = grid.cell();
  grid.build(points.size(), [&](std::size_t i, auto&& add) {
    add(grid.index(grid.coord(points[i].x, 0), grid.coord(points[i].y, 1), grid.coord(points[i].z, 2)));
  });
  const int reach = static_cast<int>(std::ceil(cap / cell));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.vertex_count(), 1024), [&](const auto& range) {
    for (std::size_t v = range.begin(); v != range.end(); ++v) {
      const Vec3f q = mesh.positions[v];
      bool far = false;
      for (int a = 0; a < 3; ++a) far = far || q[a] < lo[a] - cap || q[a] > hi[a] + cap;
      if (far) continue;
      float best2 = cap * cap;
      const int cx = grid.coord(q.x, 0), cy = grid.coord(q.y, 1), cz = grid.coord(q.z, 2);
      for (int z = std::max(0, cz - reach); z <= std::min(grid.dim(2) - 1, cz + reach); ++z)
        for (int y = std::max(0, cy - reach); y <= std::min(grid.dim(1) - 1, cy + reach); ++y)
          for (int x = std::max(0, cx - reach); x <= std::min(grid.dim(0) - 1, cx + reach); ++x)
            for (const std::uint32_t i : grid.items(grid.index(x, y, z))) {
              const Vec3f d = points[i] - q;
              best2 = std::min(best2, dot(d, d));
            }
      dist[v] = std::min(cap, std::sqrt(best2));
    }
  });
  return dist;
}

}  // namespace holefill::eval
