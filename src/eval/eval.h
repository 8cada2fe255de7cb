#pragma once
// holefill::eval: how faithful a reconstruction is to what the scanner saw,
// measured both ways: from every observed point to the mesh (lost or
// displaced detail), and from the mesh to the observed points (invented
// surface: hole fills, and VRIP's sheets).
#include <cstddef>
#include <span>
#include <vector>

#include "core/core.h"

namespace holefill::eval {

struct PointToMesh {
  std::size_t points = 0;
  double mean_m = 0, p90_m = 0, p99_m = 0, max_m = 0;  // distances, metres
};

// Distance from each point to the nearest point of the mesh's triangles.
// Distances beyond max_search_m are counted as max_search_m (a point that
// far has no counterpart on the mesh at all). Uses all cores.
PointToMesh point_to_mesh(std::span<const Vec3f> points, const Mesh& mesh, double max_search_m = 0.02);

struct InventedSurface {
  double area_m2 = 0;      // total area of the mesh
  double invented_m2 = 0;  // area farther than threshold_m from every point
  double fraction = 0;     // invented_m2 / area_m2 (0 for an empty mesh)
};

// The mesh area farther than threshold_m from every point: triangles are
// sampled (subdivided until their edges are below threshold_m / 4) and each
// sample's share of the area counts if its nearest point is farther.
InventedSurface invented_surface(const Mesh& mesh, std::span<const Vec3f> points, double threshold_m = 0.002);

// For each vertex of the mesh, the distance to the nearest point, metres,
// capped at max_m (> 0): a per-vertex measure of invented surface (a vertex
// farther than invented_surface's threshold from every point lies on
// surface the scanner never saw). Written as the PLY `quality` property by
// `reconstruct --evaluate`, which MeshLab colours by. All cores.
std::vector<float> vertex_distance_to_points(const Mesh& mesh, std::span<const Vec3f> points, double max_m);

}  // namespace holefill::eval
