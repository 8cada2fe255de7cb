#pragma once
// Shared helpers of the scan tests: temporary folders, an icosphere, tiny
// hand-made range grids, and a uniform hash grid for nearest-point queries.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/core.h"
#include "scan/scan.h"

namespace holefill::scan::testing {

// A fresh folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    static int counter = 0;
    path_ = std::filesystem::temp_directory_path() /
            ("holefill_scan_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// An icosphere of `subdivisions` levels, radius r about c, outward CCW.
inline Mesh icosphere(float r, Vec3f c, int subdivisions) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  std::vector<Vec3f> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                          {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (Vec3f& p : v) p = normalized(p);
  std::vector<std::array<uint32_t, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                            {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                            {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                            {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(normalized(v[a] + v[b]));
      return mid[key] = static_cast<uint32_t>(v.size() - 1);
    };
    std::vector<std::array<uint32_t, 3>> g;
    for (const auto& tri : f) {
      const uint32_t a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), cc = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, cc});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], cc, b});
      g.push_back({a, b, cc});
    }
    f = std::move(g);
  }
  Mesh m;
  for (const Vec3f& p : v) m.positions.push_back(c + p * r);
  m.triangles = f;
  return m;
}

// A cols x rows grid of points (col * dx, row * dy, z(col, row)); cells
// listed in `missing` (row * cols + col) have no point.
template <typename ZFn>
RangeScan grid_scan(int cols, int rows, float dx, float dy, ZFn z, const std::vector<int>& missing = {}) {
  RangeScan s;
  s.name = "grid";
  s.cols = cols;
  s.rows = rows;
  s.grid.assign(static_cast<std::size_t>(cols) * rows, -1);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const int cell = r * cols + c;
      if (std::find(missing.begin(), missing.end(), cell) != missing.end()) continue;
      s.grid[cell] = static_cast<std::int32_t>(s.points.size());
      s.points.push_back({c * dx, r * dy, z(c, r)});
    }
  return s;
}

// Uniform hash grid of points with cell size `radius`: "is there a point
// within radius of q" looks at the 27 surrounding cells. Points carry a
// label (the scan they came from) so a query can ignore its own scan.
class PointHash {
 public:
  explicit PointHash(float radius) : radius_(radius) {}
  void insert(Vec3f p, int label = 0) { cells_[key(p, 0, 0, 0)].push_back({p, label}); }
  bool has_point_within(Vec3f q, int ignored_label = -1) const {
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find(key(q, dx, dy, dz));
          if (it == cells_.end()) continue;
          for (const auto& [p, label] : it->second)
            if (label != ignored_label && norm(p - q) <= radius_) return true;
        }
    return false;
  }

 private:
  std::uint64_t key(Vec3f p, int dx, int dy, int dz) const {
    const auto i = [&](float v, int d) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / radius_)) + d + (1 << 20)) & 0x1fffff;
    };
    return (i(p.x, dx) << 42) | (i(p.y, dy) << 21) | i(p.z, dz);
  }
  float radius_;
  std::unordered_map<std::uint64_t, std::vector<std::pair<Vec3f, int>>> cells_;
};

}  // namespace holefill::scan::testing
