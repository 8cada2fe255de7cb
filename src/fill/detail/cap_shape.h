#pragma once
// Internal to fill/: what smooth_caps measures of each cap to choose its
// shape (fill.h, CapShape), the planar shape itself, and the checks every
// shaped cap must pass. Not included from outside the module.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/core.h"

namespace holefill::fill::detail {

// The caps of a mesh: its free vertices joined by edges, numbered by their
// smallest vertex; and the triangles with a vertex in each.
struct CapRegions {
  std::vector<std::int32_t> region;                   // per vertex: its cap, or -1 (fixed)
  std::vector<std::vector<std::uint32_t>> vertices;   // per cap, ascending
  std::vector<std::vector<std::uint32_t>> triangles;  // per cap: triangles with a vertex of it
};
CapRegions cap_regions(const Mesh& mesh, std::span<const std::uint8_t> free);

// A cap's rim (the fixed vertices next to it) and the observed surface
// round it, in the world frame of the mesh.
struct RimGeometry {
  Vec3f center{};            // mean of the rim vertices
  Vec3f normal{};            // the rim's best-fit plane, unit, toward the cap's outside
  Vec3f axis_u{}, axis_v{};  // unit axes in that plane
  double radius_m = 0;       // RMS distance of the rim vertices from center
  double extent_m = 0;       // largest distance of a rim vertex from center
  double rms_m = 0;          // RMS distance of the rim vertices to the plane
  // Angle between the observed surface's normal and the plane's normal,
  // fitted at the rim: 0 where the surface runs on into the plane, 90 where
  // it meets the plane at a right angle (a base on a table).
  double rim_angle_deg = 0;
  // How much that angle changes per unit length away from the rim, times
  // radius_m (radians): the surface's curvature across the rim in units of
  // the hole's size. 0 for a straight wall (a cylinder's side), sin(theta)
  // for a sphere whose cap of half angle theta is missing.
  double turn = 0;
  std::size_t rim_vertices = 0;
};

// Measures every cap's rim. `voxel_m` sets how far into the observed
// surface the fit reaches (at most 8 voxels or half the rim's radius).
// Cost: one pass over the triangles, plus each cap's triangles and band.
std::vector<RimGeometry> measure_rims(const Mesh& mesh, const CapRegions& caps, double voxel_m);

// The planar cap: cap `cap`'s free vertices placed in the rim's plane by a
// Tutte embedding (each the mean of its neighbours; the rim vertices
// projected onto the plane and held), written into `positions`. Returns
// false, leaving positions as they were, if the solve fails or a triangle
// of the cap comes out flipped or of zero area (a rim that is not convex
// enough for the embedding).
bool place_planar(const Mesh& mesh, const CapRegions& caps, std::size_t cap, const RimGeometry& rim,
                  std::vector<Vec3f>& positions);

// The pairs of triangles of cap `cap` that share an edge.
using TrianglePairs = std::vector<std::array<std::uint32_t, 2>>;
TrianglePairs triangle_pairs(const Mesh& mesh, const CapRegions& caps, std::size_t cap);

// The triangles of cap `cap` that fold, ascending: of zero area, or bent by
// more than kMaxBendDeg against a triangle sharing an edge with it
// (`pairs`); and the largest bend, degrees.
inline constexpr double kMaxBendDeg = 150;
std::vector<std::uint32_t> folded_triangles(const Mesh& mesh, std::span<const Vec3f> positions, const CapRegions& caps,
                                            std::size_t cap, const TrianglePairs& pairs, double& max_bend_deg);

// The vertices of cap `cap` beyond the reach its hole warrants: moved from
// `lid_positions` by more than the rim's radius plus a voxel, or farther
// from the rim's centre than 1.25 times its extent plus a voxel (a
// hemisphere is the most a round rim warrants).
std::size_t out_of_reach(std::span<const Vec3f> positions, std::span<const Vec3f> lid_positions, const CapRegions& caps,
                         std::size_t cap, const RimGeometry& rim, double voxel_m);

}  // namespace holefill::fill::detail
