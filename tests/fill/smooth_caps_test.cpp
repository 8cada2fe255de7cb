// smooth_caps on a real merge: a sphere whose top returned no data. With
// the true evidence the cap rises onto the sphere; told that everything
// the cut labelled outside had been carved, it must stay out of that space;
// with the grid as a bound, inside the grid.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "extract/extract.h"
#include "fill/fill.h"
#include "merge/merge.h"
#include "scan/scan.h"
#include "shapes/shapes.h"

namespace holefill::fill {
namespace {

constexpr float kRadius = 0.035f;

struct CappedSphere {
  volume::Volume merged, filled;
  Mesh mesh;
};

CappedSphere capped_sphere() {
  const Mesh sphere = shapes::shape_mesh({.kind = shapes::Kind::kSphere, .scale = kRadius}, 0.0007f);
  std::vector<scan::AlignedScan> scans;
  for (const scan::SimulatedScan& s : scan::simulate(
           sphere,
           {.views = 16, .spacing_m = 0.0005f, .no_data_caps = {{.direction = {0, 1, 0}, .half_angle_deg = 40}}})) {
    scan::AlignedScan a{.scan = s.scan, .to_world = s.to_world, .mesh = {}};
    a.mesh = scan::triangulate(a.scan);
    scans.push_back(std::move(a));
  }
  volume::Volume merged =
      merge::merge_scans(scans, {.voxel_size_m = 0.001, .ramp_voxels = 3, .carve_margin_voxels = 1});
  volume::Volume filled = merged;
  fill_mincut(filled);
  Mesh mesh = extract::extract_mesh(filled, {.fill = extract::Fill::kVrip});
  return {std::move(merged), std::move(filled), std::move(mesh)};
}

// Vertices whose nearest voxel and its six neighbours are all EMPTY.
std::size_t vertices_deep_in_empty(const Mesh& mesh, const volume::Volume& v) {
  const volume::DenseArrays dense = volume::to_dense(v);
  const Dims d = v.dims();
  const auto empty_at = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= d.x || y >= d.y || z >= d.z) return false;
    return dense.states[static_cast<std::size_t>(x + d.x * (y + std::int64_t{d.y} * z))] == 0;
  };
  std::size_t count = 0;
  for (const Vec3f& p : mesh.positions) {
    const int x = static_cast<int>(std::lround((p.x - v.origin_m()[0]) / v.voxel_size_m()));
    const int y = static_cast<int>(std::lround((p.y - v.origin_m()[1]) / v.voxel_size_m()));
    const int z = static_cast<int>(std::lround((p.z - v.origin_m()[2]) / v.voxel_size_m()));
    count += empty_at(x, y, z) && empty_at(x - 1, y, z) && empty_at(x + 1, y, z) && empty_at(x, y - 1, z) &&
             empty_at(x, y + 1, z) && empty_at(x, y, z - 1) && empty_at(x, y, z + 1);
  }
  return count;
}

TEST(SmoothCaps, CapRisesOntoTheSphereButNeverIntoCarvedSpace) {
  const CappedSphere c = capped_sphere();
  // The merge's box ends a few voxels above the highest scan point, below
  // the sphere's top: the cap may leave it.
  Mesh round = c.mesh;
  const SmoothCapsStats free_to_rise = smooth_caps(round, c.filled, c.merged, {.grid_is_bound = false});
  EXPECT_GE(free_to_rise.caps, 1u);
  EXPECT_EQ(free_to_rise.kept_caps, 0u);
  EXPECT_GT(free_to_rise.max_move_m, 0.005);  // the lid is some 8 mm below the top
  EXPECT_EQ(round.triangles, c.mesh.triangles);
  double top = -1;
  for (const Vec3f& p : round.positions) top = std::max(top, static_cast<double>(p.y));
  EXPECT_NEAR(top, kRadius, 0.0015);
  // It rose into space the cut had labelled outside (EMPTY after the cut,
  // UNSEEN before): allowed, since no line of sight crossed it.
  EXPECT_GT(vertices_deep_in_empty(round, c.filled), 100u);

  // Told that nothing was UNSEEN before the cut, every EMPTY voxel counts
  // as carved: the cap may not rise into the space above the lid.
  const volume::Volume nothing_unseen(c.merged.dims(), c.merged.voxel_size_m(), c.merged.origin_m(),
                                      volume::Element::empty());
  Mesh held = c.mesh;
  const SmoothCapsStats stats = smooth_caps(held, c.filled, nothing_unseen);
  EXPECT_GT(stats.pinned_vertices + stats.kept_caps, 0u);
  EXPECT_EQ(vertices_deep_in_empty(held, c.filled), 0u);
  EXPECT_EQ(vertices_deep_in_empty(c.mesh, c.filled), 0u);  // the cut's own surface never is

  // With the grid as a bound, the cap stops within half a voxel of its
  // last voxel centres.
  Mesh boxed = c.mesh;
  smooth_caps(boxed, c.filled, c.merged);
  const double grid_top = c.filled.origin_m()[1] + (c.filled.dims().y - 1) * c.filled.voxel_size_m();
  EXPECT_LT(grid_top, kRadius - 0.002);
  for (const Vec3f& p : boxed.positions) EXPECT_LE(p.y, grid_top + 0.5 * c.filled.voxel_size_m() + 1e-6);

  const volume::Volume other_shape(Dims{4, 4, 4}, 0.001, c.merged.origin_m());
  EXPECT_THROW(smooth_caps(held, c.filled, other_shape), InputError);
}

}  // namespace
}  // namespace holefill::fill
