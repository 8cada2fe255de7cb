#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "eval/eval.h"

namespace holefill::eval {
namespace {

// The unit square [0,1]^2 at z = 0, as a grid of 2 n^2 triangles.
Mesh unit_square(int n) {
  Mesh mesh;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) mesh.positions.push_back({float(i) / n, float(j) / n, 0});
  auto v = [&](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      mesh.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
      mesh.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  return mesh;
}

TEST(PointToMesh, PointsAboveTheSquareAreAtTheirHeight) {
  const Mesh mesh = unit_square(8);
  std::vector<Vec3f> points;
  for (int i = 0; i < 100; ++i) points.push_back({0.01f * i, 0.37f, i < 90 ? 0.01f : 0.05f});
  const PointToMesh d = point_to_mesh(points, mesh, 1.0);
  EXPECT_EQ(d.points, 100u);
  EXPECT_NEAR(d.mean_m, 0.9 * 0.01 + 0.1 * 0.05, 1e-5);
  EXPECT_NEAR(d.p90_m, 0.01, 1e-5);  // nearest rank: the 90th smallest of 100
  EXPECT_NEAR(d.p99_m, 0.05, 1e-5);
  EXPECT_NEAR(d.max_m, 0.05, 1e-5);
}

TEST(PointToMesh, PointsBesideTheSquareMeasureToItsEdge) {
  const Mesh mesh = unit_square(4);
  const std::vector<Vec3f> points{{1.3f, 0.5f, 0.4f}, {-0.3f, -0.4f, 0}};
  const PointToMesh d = point_to_mesh(points, mesh, 10.0);
  EXPECT_NEAR(d.max_m, 0.5, 1e-5);
  EXPECT_NEAR(d.mean_m, 0.5, 1e-5);
}

TEST(PointToMesh, FarPointsAreCappedAtTheSearchRadius) {
  const Mesh mesh = unit_square(4);
  const std::vector<Vec3f> points{{0.5f, 0.5f, 3.0f}};
  EXPECT_NEAR(point_to_mesh(points, mesh, 0.25).max_m, 0.25, 1e-6);
}

TEST(InventedSurface, HalfTheSquareObservedInventsTheOtherHalf) {
  const Mesh mesh = unit_square(10);
  std::vector<Vec3f> points;
  for (int j = 0; j <= 100; ++j)
    for (int i = 0; i <= 40; ++i) points.push_back({0.01f * i, 0.01f * j, 0.0f});  // x in [0, 0.4]
  const InventedSurface s = invented_surface(mesh, points, 0.05);
  EXPECT_NEAR(s.area_m2, 1.0, 1e-5);
  // Farther than 0.05 from x <= 0.4: x > 0.45, 55 % of the area.
  EXPECT_NEAR(s.fraction, 0.55, 0.02);
}

TEST(InventedSurface, FullyObservedMeshInventsNothing) {
  const Mesh mesh = unit_square(3);
  std::vector<Vec3f> points;
  for (int j = 0; j <= 50; ++j)
    for (int i = 0; i <= 50; ++i) points.push_back({0.02f * i, 0.02f * j, 0.001f});
  EXPECT_EQ(invented_surface(mesh, points, 0.05).invented_m2, 0.0);
}

// Each vertex's distance to the nearest point, exact where a point is
// within the cap, the cap beyond it: points on the line x = 0.4 of a square
// with vertices every 0.1.
TEST(VertexDistanceToPoints, IsTheDistanceToTheNearestPointCapped) {
  const Mesh mesh = unit_square(10);
  std::vector<Vec3f> points;
  for (int j = 0; j <= 100; ++j) points.push_back({0.4f, 0.01f * j, 0.0f});
  const std::vector<float> d = vertex_distance_to_points(mesh, points, 0.25);
  ASSERT_EQ(d.size(), mesh.vertex_count());
  for (std::size_t v = 0; v < d.size(); ++v) {
    const float expected = std::min(0.25f, std::abs(mesh.positions[v].x - 0.4f));
    EXPECT_NEAR(d[v], expected, 1e-6) << v;
  }
  EXPECT_EQ(vertex_distance_to_points(mesh, {}, 0.5), std::vector<float>(mesh.vertex_count(), 0.5f));
}

}  // namespace
}  // namespace holefill::eval
