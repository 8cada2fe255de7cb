#include <gtest/gtest.h>

#include <cmath>

#include "scan/scan.h"
#include "scan_test_util.h"

namespace holefill::scan {
namespace {

using testing::grid_scan;

const auto kFlat = [](int, int) { return 0.0f; };

Vec3f face_normal(const Mesh& m, std::size_t f) {
  const auto& t = m.triangles[f];
  return cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
}

TEST(ScanTriangulate, FullBlockGivesTwoTrianglesFacingTheScanner) {
  const ScanMesh m = triangulate(grid_scan(2, 2, 1, 1, kFlat));
  ASSERT_EQ(m.mesh.face_count(), 2u);
  EXPECT_EQ(m.mesh.vertex_count(), 4u);
  for (std::size_t f = 0; f < 2; ++f) EXPECT_GT(face_normal(m.mesh, f).z, 0);
  for (const Vec3f& n : m.normals) EXPECT_EQ(n, (Vec3f{0, 0, 1}));
  EXPECT_FLOAT_EQ(m.grid_spacing_m, 1.0f);
}

TEST(ScanTriangulate, ThreeValidCellsGiveOneTriangle) {
  const ScanMesh m = triangulate(grid_scan(2, 2, 1, 1, kFlat, {3}));
  ASSERT_EQ(m.mesh.face_count(), 1u);
  EXPECT_GT(face_normal(m.mesh, 0).z, 0);
  EXPECT_EQ(triangulate(grid_scan(2, 2, 1, 1, kFlat, {1, 2})).mesh.face_count(), 0u);
}

TEST(ScanTriangulate, MirroredGridStillFacesTheScanner) {
  // x decreasing with the column index flips the grid's handedness.
  const ScanMesh m = triangulate(grid_scan(4, 3, -1, 1, kFlat));
  ASSERT_EQ(m.mesh.face_count(), 12u);
  for (std::size_t f = 0; f < m.mesh.face_count(); ++f) EXPECT_GT(face_normal(m.mesh, f).z, 0);
}

TEST(ScanTriangulate, TrianglesWithLongEdgesAreDropped) {
  // A 5 x 5 plane with one cell lifted far towards the scanner: the four
  // blocks around it bridge a depth discontinuity.
  const auto z = [](int c, int r) { return (c == 2 && r == 2) ? 10.0f : 0.0f; };
  const ScanMesh m = triangulate(grid_scan(5, 5, 1, 1, z), {.max_edge_factor = 4});
  // Each of those blocks is split along the diagonal that avoids the lifted
  // point, so one triangle per block touches it.
  EXPECT_EQ(m.mesh.face_count(), 32u - 4u);
  for (const auto& t : m.mesh.triangles)
    for (uint32_t v : t) EXPECT_NE(v, 12u);
  EXPECT_EQ(m.confidence[12], 0.0f);
}

TEST(ScanTriangulate, GridSpacingIsTheMedianNeighbourDistance) {
  const ScanMesh m = triangulate(grid_scan(6, 6, 0.002f, 0.002f, kFlat));
  EXPECT_FLOAT_EQ(m.grid_spacing_m, 0.002f);
}

TEST(ScanTriangulate, ConfidenceRampsUpFromBoundaryAndHoles) {
  // 11 x 11 plane with a hole at the centre cell (5, 5); ramp of 2 cells.
  const ScanMesh m = triangulate(grid_scan(11, 11, 1, 1, kFlat, {5 * 11 + 5}), {.edge_falloff_cells = 2});
  const auto conf = [&](int c, int r) {
    const RangeScan s = grid_scan(11, 11, 1, 1, kFlat, {5 * 11 + 5});
    return m.confidence[s.grid[r * 11 + c]];
  };
  EXPECT_FLOAT_EQ(conf(0, 0), 0.0f);  // on the border
  EXPECT_FLOAT_EQ(conf(4, 5), 0.0f);  // next to the hole
  EXPECT_FLOAT_EQ(conf(1, 5), 0.5f);  // one cell inside the border
  EXPECT_FLOAT_EQ(conf(3, 5), 0.5f);  // one cell from the hole's edge
  EXPECT_FLOAT_EQ(conf(2, 8), 1.0f);  // two cells in, far from the hole
}

TEST(ScanTriangulate, ConfidenceIsTheCosineToTheLineOfSight) {
  const float slope = std::tan(0.5f);  // 0.5 rad tilt about the y axis
  const ScanMesh m =
      triangulate(grid_scan(9, 9, 1, 1, [&](int c, int) { return slope * c; }), {.edge_falloff_cells = 0});
  for (std::size_t i = 0; i < m.confidence.size(); ++i) {
    EXPECT_NEAR(m.confidence[i], std::cos(0.5f), 1e-5f);
    EXPECT_NEAR(m.normals[i].x, -std::sin(0.5f), 1e-5f);
  }
}

TEST(ScanTriangulate, FileConfidenceMultiplies) {
  RangeScan s = grid_scan(3, 3, 1, 1, kFlat);
  s.confidence.assign(9, 0.25f);
  const ScanMesh m = triangulate(s, {.edge_falloff_cells = 0});
  for (float c : m.confidence) EXPECT_FLOAT_EQ(c, 0.25f);
}

TEST(ScanTriangulate, InvalidOptionsAreInputErrors) {
  const RangeScan s = grid_scan(2, 2, 1, 1, kFlat);
  EXPECT_THROW(triangulate(s, {.max_edge_factor = 1}), InputError);
  EXPECT_THROW(triangulate(s, {.edge_falloff_cells = -1}), InputError);
}

}  // namespace
}  // namespace holefill::scan
