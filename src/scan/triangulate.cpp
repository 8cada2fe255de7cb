// Range grid -> triangle mesh with normals and per-vertex confidence.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "scan/scan.h"

namespace holefill::scan {

namespace {

// Median distance between horizontally or vertically neighbouring points:
// the median, not the mean, because depth discontinuities give a few huge
// distances.
float median_spacing(const RangeScan& scan) {
  std::vector<float> d;
  d.reserve(scan.points.size() * 2);
  for (int r = 0; r < scan.rows; ++r)
    for (int c = 0; c < scan.cols; ++c) {
      const std::int32_t i = scan.grid[static_cast<std::size_t>(r) * scan.cols + c];
      if (i < 0) continue;
      if (c + 1 < scan.cols) {
        const std::int32_t j = scan.grid[static_cast<std::size_t>(r) * scan.cols + c + 1];
        if (j >= 0) d.push_back(norm(scan.points[j] - scan.points[i]));
      }
      if (r + 1 < scan.rows) {
        const std::int32_t j = scan.grid[static_cast<std::size_t>(r + 1) * scan.cols + c];
        if (j >= 0) d.push_back(norm(scan.points[j] - scan.points[i]));
      }
    }
  if (d.empty()) return 0;
  const auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return *mid;
}

// Chamfer distance (1 along axes, sqrt 2 along diagonals) from each cell to
// the nearest cell that is not `inside`; cells beyond the grid count as
// outside, so a valid cell next to a hole or the border is at 1. Two passes,
// forward and backward, are exact for this metric.
std::vector<float> distance_to_outside(const std::vector<bool>& inside, int cols, int rows) {
  constexpr float kDiag = 1.41421356f;
  const float inf = std::numeric_limits<float>::max() / 4;
  std::vector<float> d(inside.size());
  for (std::size_t i = 0; i < inside.size(); ++i) d[i] = inside[i] ? inf : 0;
  const auto at = [&](int r, int c) -> float {
    if (r < 0 || c < 0 || r >= rows || c >= cols) return 0;
    return d[static_cast<std::size_t>(r) * cols + c];
  };
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      float& v = d[static_cast<std::size_t>(r) * cols + c];
      if (v == 0) continue;
      v = std::min({v, at(r, c - 1) + 1, at(r - 1, c) + 1, at(r - 1, c - 1) + kDiag, at(r - 1, c + 1) + kDiag});
    }
  for (int r = rows - 1; r >= 0; --r)
    for (int c = cols - 1; c >= 0; --c) {
      float& v = d[static_cast<std::size_t>(r) * cols + c];
      if (v == 0) continue;
      v = std::min({v, at(r, c + 1) + 1, at(r + 1, c) + 1, at(r + 1, c + 1) + kDiag, at(r + 1, c - 1) + kDiag});
    }
  return d;
}

}  // namespace

ScanMesh triangulate(const RangeScan& scan, const TriangulateOptions& opts) {
  if (!(opts.max_edge_factor > 1))
    throw InputError(fmt::format("{}: max_edge_factor {} not > 1", scan.name, opts.max_edge_factor));
  if (!(opts.edge_falloff_cells >= 0))
    throw InputError(fmt::format("{}: edge_falloff_cells {} not >= 0", scan.name, opts.edge_falloff_cells));
  const std::size_t n = scan.points.size();
  if (scan.cols < 0 || scan.rows < 0 ||
      scan.grid.size() != static_cast<std::size_t>(scan.cols) * static_cast<std::size_t>(scan.rows))
    throw InputError(fmt::format("{}: grid of {} cells does not match {} cols * {} rows", scan.name, scan.grid.size(),
                                 scan.cols, scan.rows));
  for (std::int32_t i : scan.grid)
    if (i >= 0 && static_cast<std::size_t>(i) >= n)
      throw InputError(fmt::format("{}: grid index {} >= point count {}", scan.name, i, n));
  if (!scan.confidence.empty() && scan.confidence.size() != n)
    throw InputError(fmt::format("{}: {} confidences for {} points", scan.name, scan.confidence.size(), n));

  ScanMesh out;
  out.mesh.positions = scan.points;
  out.grid_spacing_m = median_spacing(scan);
  const float max_edge = opts.max_edge_factor * out.grid_spacing_m;
  const float max_edge2 = max_edge * max_edge;
  const auto short_enough = [&](std::int32_t a, std::int32_t b) {
    const Vec3f d = scan.points[b] - scan.points[a];
    return dot(d, d) <= max_edge2;
  };
  auto& tris = out.mesh.triangles;
  const auto add = [&](std::int32_t a, std::int32_t b, std::int32_t c) {
    if (short_enough(a, b) && short_enough(b, c) && short_enough(c, a))
      tris.push_back({static_cast<uint32_t>(a), static_cast<uint32_t>(b), static_cast<uint32_t>(c)});
  };
  // Every triangle is wound the same way in (col, row) order; whether that
  // faces +z depends on how the grid maps to x and y, settled below.
  for (int r = 0; r + 1 < scan.rows; ++r)
    for (int c = 0; c + 1 < scan.cols; ++c) {
      const std::size_t base = static_cast<std::size_t>(r) * scan.cols + c;
      // Around the block: (r,c), (r,c+1), (r+1,c+1), (r+1,c).
      const std::int32_t q[4] = {scan.grid[base], scan.grid[base + 1], scan.grid[base + scan.cols + 1],
                                 scan.grid[base + scan.cols]};
      const int valid = (q[0] >= 0) + (q[1] >= 0) + (q[2] >= 0) + (q[3] >= 0);
      if (valid == 4) {
        // Split along the shorter diagonal: the better-shaped pair.
        const Vec3f d02 = scan.points[q[2]] - scan.points[q[0]];
        const Vec3f d13 = scan.points[q[3]] - scan.points[q[1]];
        if (dot(d02, d02) <= dot(d13, d13)) {
          add(q[0], q[1], q[2]);
          add(q[0], q[2], q[3]);
        } else {
          add(q[0], q[1], q[3]);
          add(q[1], q[2], q[3]);
        }
      } else if (valid == 3) {
        std::int32_t t[3];
        int k = 0;
        for (std::int32_t i : q)
          if (i >= 0) t[k++] = i;
        add(t[0], t[1], t[2]);
      }
    }

  // Orient towards the scanner: the grid's handedness is global, so one
  // decision for the whole scan (by total projected area) keeps the mesh
  // consistently oriented even where noise folds single triangles over.
  double projected = 0;
  std::vector<Vec3f> face_normals(tris.size());
  for (std::size_t f = 0; f < tris.size(); ++f) {
    const auto& t = tris[f];
    face_normals[f] = cross(scan.points[t[1]] - scan.points[t[0]], scan.points[t[2]] - scan.points[t[0]]);
    projected += face_normals[f].z;
  }
  if (projected < 0) {
    for (auto& t : tris) std::swap(t[1], t[2]);
    for (Vec3f& fn : face_normals) fn = -fn;
  }

  // Area-weighted vertex normals: the cross product's length is twice the area.
  std::vector<Vec3f> sum(n);
  std::vector<bool> in_mesh(n, false);
  for (std::size_t f = 0; f < tris.size(); ++f)
    for (uint32_t v : tris[f]) {
      sum[v] += face_normals[f];
      in_mesh[v] = true;
    }
  out.normals.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3f nn = normalized(sum[i]);
    out.normals[i] = (in_mesh[i] && nn != Vec3f{}) ? nn : Vec3f{0, 0, 1};
  }

  // Falloff near the grid border and holes; a point that no triangle kept
  // (isolated, or cut off by long edges) counts as a hole too.
  std::vector<bool> inside(scan.grid.size(), false);
  for (std::size_t cell = 0; cell < scan.grid.size(); ++cell)
    inside[cell] = scan.grid[cell] >= 0 && in_mesh[scan.grid[cell]];
  const std::vector<float> dist = distance_to_outside(inside, scan.cols, scan.rows);
  out.confidence.assign(n, 0.0f);
  for (std::size_t cell = 0; cell < scan.grid.size(); ++cell) {
    if (!inside[cell]) continue;
    const auto i = static_cast<std::size_t>(scan.grid[cell]);
    // A boundary cell is at distance 1 from the outside: weight 0 there.
    const float falloff =
        opts.edge_falloff_cells > 0 ? std::clamp((dist[cell] - 1) / opts.edge_falloff_cells, 0.0f, 1.0f) : 1.0f;
    float c = std::clamp(out.normals[i].z, 0.0f, 1.0f) * falloff;
    if (!scan.confidence.empty()) c *= scan.confidence[i];
    out.confidence[i] = c;
  }
  return out;
}

}  // namespace holefill::scan
