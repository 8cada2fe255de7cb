#pragma once
// The marching-cubes case table, built once at start-up (in
// marching_cubes.cpp) from one rule per cube face. Internal to
// holefill::mesh; tests include it to check the table itself.
#include <array>
#include <cstdint>

namespace holefill::mesh::detail {

// Cube corners are numbered x + 2y + 4z for corner (x, y, z) in {0,1}^3.
// Cube edges: 0..3 run along x at (y, z) = (e & 1, e >> 1); 4..7 along y at
// (x, z) = ((e-4) & 1, (e-4) >> 1); 8..11 along z at (x, y) = ((e-8) & 1,
// (e-8) >> 1). In triangles, ids 12 + i name the centre vertex of the i-th
// polygon that needed one.
inline constexpr int kCentreBase = 12;

struct CubeCase {
  std::uint8_t tri_count = 0;
  std::uint8_t centre_count = 0;
  std::uint16_t edge_mask = 0;  // bit e set when cube edge e is crossed
  // Triangles, counter-clockwise seen from outside (larger values).
  std::array<std::array<std::uint8_t, 3>, 12> tris{};
  // Polygons fanned around an extra centre vertex: edges
  // centre_edges[centre_begin[i] .. centre_begin[i] + centre_size[i]).
  std::array<std::uint8_t, 4> centre_begin{};
  std::array<std::uint8_t, 4> centre_size{};
  std::array<std::uint8_t, 12> centre_edges{};
};

// The two corners of cube edge e (lower corner first along the edge's axis).
std::array<int, 2> edge_corners(int edge);

// The table for all 256 inside-corner masks (bit i set: corner i inside).
const std::array<CubeCase, 256>& cube_cases();

}  // namespace holefill::mesh::detail
