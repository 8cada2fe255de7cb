#pragma once
// Hand-made range scans for the merge tests: a height field z = f(x, y)
// sampled on a regular grid in the scan frame (seen from +z), triangulated
// two triangles per full cell, with unit normals and confidence 1. Built here
// rather than with scan::triangulate so that the weights are known exactly.
#include <cmath>
#include <functional>
#include <optional>

#include "scan/scan.h"

namespace holefill::merge::testing {

// f returns the height at (x, y), or nothing where the grid has no point.
inline scan::AlignedScan height_field_scan(const std::function<std::optional<float>(float, float)>& f, float x0,
                                           float y0, float spacing, int cols, int rows,
                                           scan::RigidTransform to_world = {}) {
  scan::AlignedScan s;
  s.scan.name = "synthetic.ply";
  s.scan.cols = cols;
  s.scan.rows = rows;
  s.scan.grid.assign(static_cast<std::size_t>(cols) * rows, -1);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const float x = x0 + c * spacing, y = y0 + r * spacing;
      if (const auto z = f(x, y)) {
        s.scan.grid[static_cast<std::size_t>(r) * cols + c] = static_cast<std::int32_t>(s.scan.points.size());
        s.scan.points.push_back({x, y, *z});
      }
    }
  s.to_world = to_world;
  s.mesh.mesh.positions = s.scan.points;
  s.mesh.grid_spacing_m = spacing;
  auto at = [&](int c, int r) { return s.scan.grid[static_cast<std::size_t>(r) * cols + c]; };
  for (int r = 0; r + 1 < rows; ++r)
    for (int c = 0; c + 1 < cols; ++c) {
      const int a = at(c, r), b = at(c + 1, r), d = at(c, r + 1), e = at(c + 1, r + 1);
      if (a < 0 || b < 0 || d < 0 || e < 0) continue;
      s.mesh.mesh.triangles.push_back({std::uint32_t(a), std::uint32_t(b), std::uint32_t(e)});
      s.mesh.mesh.triangles.push_back({std::uint32_t(a), std::uint32_t(e), std::uint32_t(d)});
    }
  // Normals by central differences of f, facing the scanner (+z).
  for (const Vec3f& p : s.scan.points) {
    const float h = spacing * 0.25f;
    const auto zx0 = f(p.x - h, p.y), zx1 = f(p.x + h, p.y), zy0 = f(p.x, p.y - h), zy1 = f(p.x, p.y + h);
    Vec3f n{0, 0, 1};
    if (zx0 && zx1 && zy0 && zy1) n = normalized(Vec3f{-(*zx1 - *zx0) / (2 * h), -(*zy1 - *zy0) / (2 * h), 1.0f});
    s.mesh.normals.push_back(n);
    s.mesh.confidence.push_back(1.0f);
  }
  return s;
}

// A flat square at height z over [-half, half]^2, spacing apart.
inline scan::AlignedScan plane_scan(float z, float half, float spacing) {
  const int n = static_cast<int>(std::lround(2 * half / spacing)) + 1;
  return height_field_scan([z](float, float) { return std::optional<float>(z); }, -half, -half, spacing, n, n);
}

// The hemisphere of radius r about the scan-frame origin facing +z, sampled
// where x^2 + y^2 < r^2.
inline scan::AlignedScan hemisphere_scan(float r, float spacing, scan::RigidTransform to_world = {}) {
  const int n = static_cast<int>(std::ceil(2 * r / spacing)) + 1;
  const float x0 = -spacing * (n - 1) / 2.0f;
  return height_field_scan(
      [r](float x, float y) -> std::optional<float> {
        const float q = r * r - x * x - y * y;
        if (q <= 0) return std::nullopt;
        return std::sqrt(q);
      },
      x0, x0, spacing, n, n, to_world);
}

}  // namespace holefill::merge::testing
