#pragma once
// Known-answer inputs for the pipeline tests: an implicit shape (shapes.h)
// meshed finely, moved rigidly, scanned by the virtual scanner and written to
// a temporary folder in the Stanford format, so that reconstruct() reads it
// back through the real .conf and PLY readers; and the distance of a
// reconstruction's vertices to the true surface, in voxels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/core.h"
#include "scan/scan.h"
#include "shapes/shapes.h"

namespace holefill::pipeline::testing {

// A fresh temporary folder, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("holefill_pipeline_") + (info ? info->name() : "test") + "_" +
                       std::to_string(std::random_device{}());
    std::replace(name.begin(), name.end(), '/', '_');
    path_ = std::filesystem::temp_directory_path() / name;
    std::filesystem::create_directories(path_);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// The scale that makes the shape's largest extent `size_m` metres.
inline float scale_for_size(shapes::Kind kind, float size_m) {
  const shapes::Shape unit{.kind = kind};
  const Vec3f extent = unit.bounds_max() - unit.bounds_min();
  return size_m / std::max({extent.x, extent.y, extent.z});
}

// A shape and the rigid motion applied to it before scanning:
// world = motion.to_world(shape frame).
struct Scene {
  shapes::Shape shape;
  scan::RigidTransform motion{};
};

struct ScanSetup {
  float mesh_voxel_m = 0;  // marching-cubes voxel of the shape's mesh (fine)
  int views = 24;          // Fibonacci views
  float spacing_m = 0;     // scanner grid spacing
  // Misalignment of the written poses (scan::SimOptions): sigmas of the
  // translation per axis and of the rotation angle.
  float misalign_translation_m = 0;
  float misalign_rotation_rad = 0;  // the first scan's pose is always exact (alignment keeps it)
  std::vector<scan::SimOptions::NoDataCap> no_data_caps{};  // parts of the surface that return no data
  // A turntable under the object (scan::SimOptions::turntable_height_m): the
  // views then sit in a ring raised by elevation_deg, plus one from above.
  std::optional<float> turntable_height_m{};
  float elevation_deg = 0;
};

struct WrittenScans {
  std::filesystem::path conf;   // DIR/scans.conf
  std::vector<Vec3f> points_m;  // every scan point, world
};

// Meshes scene.shape at setup.mesh_voxel_m, moves the mesh by scene.motion,
// scans it and writes DIR/scans.conf with its scans.
inline WrittenScans write_scene_scans(const Scene& scene, const ScanSetup& setup, const std::filesystem::path& dir) {
  Mesh mesh = shapes::shape_mesh(scene.shape, setup.mesh_voxel_m);
  for (Vec3f& p : mesh.positions) p = scene.motion.to_world(p);
  const auto scans = scan::simulate(
      mesh, {.views = setup.views,
             .layout = setup.turntable_height_m ? scan::ViewLayout::kTurntable : scan::ViewLayout::kFibonacci,
             .spacing_m = setup.spacing_m,
             .misalign_translation_m = setup.misalign_translation_m,
             .misalign_rotation_rad = setup.misalign_rotation_rad,
             .no_data_caps = setup.no_data_caps,
             .turntable_height_m = setup.turntable_height_m,
             .elevation_deg = setup.elevation_deg});
  auto scans_written = scans;
  scans_written[0].to_world = scans_written[0].true_to_world;
  scan::write_scans(dir, scans_written);
  WrittenScans out{.conf = dir / "scans.conf", .points_m = {}};
  for (const auto& s : scans_written)
    for (const Vec3f& p : s.scan.points) out.points_m.push_back(s.to_world.to_world(p));
  return out;
}

// Whether any of a set of points lies within `radius` of a query point:
// a hash of cells of edge `radius`, searched over the 27 cells around.
class PointHash {
 public:
  PointHash(std::span<const Vec3f> points, float radius) : points_(points), radius_(radius) {
    for (std::size_t i = 0; i < points.size(); ++i) cells_[key(cell(points[i]))].push_back(i);
  }
  bool has_point_within(Vec3f q) const {
    const auto c = cell(q);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = cells_.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
          if (it == cells_.end()) continue;
          for (const std::size_t i : it->second)
            if (norm(points_[i] - q) <= radius_) return true;
        }
    return false;
  }

 private:
  std::array<std::int64_t, 3> cell(Vec3f p) const {
    return {static_cast<std::int64_t>(std::floor(p.x / radius_)), static_cast<std::int64_t>(std::floor(p.y / radius_)),
            static_cast<std::int64_t>(std::floor(p.z / radius_))};
  }
  static std::uint64_t key(std::array<std::int64_t, 3> c) {
    return (static_cast<std::uint64_t>(c[0]) * 73856093u) ^ (static_cast<std::uint64_t>(c[1]) * 19349663u) ^
           (static_cast<std::uint64_t>(c[2]) * 83492791u);
  }
  std::span<const Vec3f> points_;
  float radius_;
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> cells_;
};

// Face counts of the mesh's vertex-connected components, largest first.
inline std::vector<std::size_t> component_face_counts(const Mesh& mesh) {
  std::vector<std::uint32_t> parent(mesh.positions.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const auto& t : mesh.triangles) {
    parent[find(t[1])] = find(t[0]);
    parent[find(t[2])] = find(t[0]);
  }
  std::unordered_map<std::uint32_t, std::size_t> faces;
  for (const auto& t : mesh.triangles) ++faces[find(t[0])];
  std::vector<std::size_t> counts;
  for (const auto& [root, n] : faces) counts.push_back(n);
  std::sort(counts.rbegin(), counts.rend());
  return counts;
}

// Distances of a mesh's vertices to the shape's surface, in voxels, split
// into vertices near the scan points (within one voxel of one: the surface
// was observed there) and the others (inferred by the hole filler).
struct SurfaceError {
  double max_voxels = 0;            // over the observed vertices
  double rms_voxels = 0;            // over the observed vertices
  double fraction_beyond_half = 0;  // of the observed vertices, farther than half a voxel
  double unobserved_fraction = 0;   // of all vertices, those with no scan point within a voxel
  double unobserved_max_voxels = 0;
};

// |value| of the implicit shape is its distance to the surface near the
// surface (exact for the sphere and the torus, an underestimate of at most
// a quarter of the blend radius where tori are blended).
inline SurfaceError surface_error(const Mesh& mesh, const Scene& scene, std::span<const Vec3f> scan_points_m,
                                  double voxel_m) {
  SurfaceError e;
  const PointHash near(scan_points_m, static_cast<float>(voxel_m));
  double sum2 = 0;
  std::size_t observed = 0, beyond = 0, unobserved = 0;
  for (const Vec3f& p : mesh.positions) {
    const double d = std::abs(scene.shape.value(scene.motion.to_scan(p))) / voxel_m;
    if (!near.has_point_within(p)) {
      ++unobserved;
      e.unobserved_max_voxels = std::max(e.unobserved_max_voxels, d);
      continue;
    }
    ++observed;
    e.max_voxels = std::max(e.max_voxels, d);
    sum2 += d * d;
    beyond += d > 0.5;
  }
  if (observed > 0) {
    e.rms_voxels = std::sqrt(sum2 / static_cast<double>(observed));
    e.fraction_beyond_half = static_cast<double>(beyond) / static_cast<double>(observed);
  }
  if (!mesh.positions.empty())
    e.unobserved_fraction = static_cast<double>(unobserved) / static_cast<double>(mesh.positions.size());
  return e;
}

// A unit quaternion (qx, qy, qz, qw) for a rotation of angle_rad about axis.
inline std::array<float, 4> axis_angle(Vec3f axis, float angle_rad) {
  const Vec3f a = normalized(axis) * std::sin(angle_rad / 2);
  return {a.x, a.y, a.z, std::cos(angle_rad / 2)};
}

// Mean and largest distance to the true surface (metres) of the vertices
// of a cap: those in a cone about a direction from the shape's centre.
struct CapError {
  double mean_m = 0, max_m = 0;
  std::size_t vertices = 0;
};

// Distances to the true surface of the mesh's vertices in a cone about
// `direction` from the shape's centre.
inline CapError cap_error(const Mesh& mesh, const shapes::Shape& shape, Vec3f direction, float half_angle_deg) {
  CapError e;
  const float cos_angle = std::cos(half_angle_deg * 3.14159265f / 180);
  double sum = 0;
  for (const Vec3f& p : mesh.positions) {
    if (dot(normalized(p - shape.center), normalized(direction)) < cos_angle) continue;
    const double d = std::abs(static_cast<double>(shape.value(p)));
    sum += d;
    e.max_m = std::max(e.max_m, d);
    ++e.vertices;
  }
  if (e.vertices > 0) e.mean_m = sum / static_cast<double>(e.vertices);
  return e;
}

}  // namespace holefill::pipeline::testing
