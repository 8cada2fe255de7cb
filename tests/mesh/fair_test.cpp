// Fairing on known answers: a spherical cap sampled as a height field, its
// middle flattened and set free, must come back round; the curvature-
// continuous energy must do better than the tangent-continuous one, as the
// analysis of radial solutions says (docs/evidence/caps.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "mesh/mesh.h"
#include "shapes/shapes.h"

namespace holefill::mesh {
namespace {

constexpr float kRadius = 35.0f;  // a sphere of radius 35 (units: the grid's spacing is 1)

// A grid of (2 n + 1)^2 vertices at spacing 1 over the top of the sphere,
// split into triangles along alternating diagonals; vertices within
// `hole` of the axis are free and flattened to the height of the hole's
// rim, as a minimum cut's lid would be.
struct CapMesh {
  Mesh mesh;
  std::vector<std::uint8_t> free;
};

CapMesh cap_mesh(int n, float hole, Vec3f shift = {}) {
  CapMesh c;
  const float rim_height = std::sqrt(kRadius * kRadius - hole * hole);
  for (int j = -n; j <= n; ++j)
    for (int i = -n; i <= n; ++i) {
      const float r2 = static_cast<float>(i * i + j * j);
      const bool inside = r2 < hole * hole;
      const float z = inside ? rim_height : std::sqrt(kRadius * kRadius - r2);
      c.mesh.positions.push_back(Vec3f{static_cast<float>(i), static_cast<float>(j), z} + shift);
      c.free.push_back(inside);
    }
  const auto at = [&](int i, int j) { return static_cast<std::uint32_t>((j + n) * (2 * n + 1) + (i + n)); };
  for (int j = -n; j < n; ++j)
    for (int i = -n; i < n; ++i) {
      if ((i + j) % 2 == 0) {
        c.mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
        c.mesh.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
      } else {
        c.mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
        c.mesh.triangles.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
      }
    }
  return c;
}

double max_error(const CapMesh& c, const std::vector<Vec3f>& positions, Vec3f centre = {}) {
  double worst = 0;
  for (std::size_t v = 0; v < positions.size(); ++v)
    if (c.free[v]) worst = std::max(worst, std::abs(static_cast<double>(norm(positions[v] - centre)) - kRadius));
  return worst;
}

TEST(FairVertices, SphericalCapComesBackRound) {
  const CapMesh c = cap_mesh(24, 15);
  const double flat = max_error(c, c.mesh.positions);
  const FairResult c1 = fair_vertices(c.mesh, c.free, {.continuity = 1});
  const FairResult c2 = fair_vertices(c.mesh, c.free, {.continuity = 2});
  const double e1 = max_error(c, c1.positions), e2 = max_error(c, c2.positions);
  std::printf("  cap of 15 on a sphere of 35: flat %.3f, continuity 1 %.3f, continuity 2 %.3f\n", flat, e1, e2);
  EXPECT_EQ(c2.regions, 1u);
  EXPECT_EQ(c2.mesh_regions, 0u);
  EXPECT_GT(flat, 3.0);
  EXPECT_LT(e1, 0.3);
  EXPECT_LT(e2, 0.1);
  EXPECT_LT(e2, e1);
  // Fixed vertices never move.
  for (std::size_t v = 0; v < c.free.size(); ++v) {
    if (!c.free[v]) {
      EXPECT_EQ(c2.positions[v], c.mesh.positions[v]);
    }
  }
}

// The same on a marching-cubes sphere (irregular slivers, as the pipeline's
// meshes are): its top 40 degrees flattened onto the lid and set free.
TEST(FairVertices, MarchingCubesSphereCapComesBackRound) {
  Mesh m = shapes::shape_mesh({.kind = shapes::Kind::kSphere, .scale = kRadius}, 1.0f);
  std::vector<std::uint8_t> free(m.positions.size(), 0);
  const float lid = kRadius * std::cos(40 * 3.14159265f / 180);
  for (std::size_t v = 0; v < m.positions.size(); ++v)
    if (m.positions[v].y > lid) free[v] = 1, m.positions[v].y = lid;
  const FairResult r = fair_vertices(m, free);
  double worst = 0, sum = 0;
  std::size_t count = 0;
  for (std::size_t v = 0; v < free.size(); ++v)
    if (free[v]) {
      const double e = std::abs(static_cast<double>(norm(r.positions[v])) - kRadius);
      worst = std::max(worst, e), sum += e, ++count;
    }
  std::printf("  marching-cubes sphere of 35, 40 degree cap: error mean %.3f max %.3f\n", sum / count, worst);
  EXPECT_EQ(r.regions, 1u);
  EXPECT_EQ(r.mesh_regions, 0u);
  EXPECT_LT(sum / count, 0.5);
  EXPECT_LT(worst, 1.5);
}

// Regions are independent: each comes out as it does alone, whatever the
// threads; a piece with no fixed vertex stays where it was.
TEST(FairVertices, RegionsAreIndependentAndUnanchoredOnesStay) {
  CapMesh a = cap_mesh(24, 15), b = cap_mesh(24, 10, {100, 0, 0});
  Mesh both = a.mesh;
  std::vector<std::uint8_t> free = a.free;
  const auto offset = static_cast<std::uint32_t>(both.positions.size());
  both.positions.insert(both.positions.end(), b.mesh.positions.begin(), b.mesh.positions.end());
  for (auto t : b.mesh.triangles) both.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  free.insert(free.end(), b.free.begin(), b.free.end());
  // A lone triangle, all free.
  const auto lone = static_cast<std::uint32_t>(both.positions.size());
  both.positions.insert(both.positions.end(), {{0, 0, 90}, {1, 0, 90}, {0, 1, 90}});
  both.triangles.push_back({lone, lone + 1, lone + 2});
  free.insert(free.end(), {1, 1, 1});

  const FairResult one = fair_vertices(both, free, {.threads = 1});
  const FairResult two = fair_vertices(both, free, {.threads = 2});
  EXPECT_EQ(one.positions, two.positions);
  EXPECT_EQ(one.regions, 3u);
  EXPECT_EQ(one.unanchored_regions, 1u);
  const FairResult alone = fair_vertices(a.mesh, a.free);
  for (std::size_t v = 0; v < a.mesh.positions.size(); ++v) EXPECT_EQ(one.positions[v], alone.positions[v]);
  for (std::uint32_t v = lone; v < lone + 3; ++v) EXPECT_EQ(one.positions[v], both.positions[v]);
}

TEST(FairVertices, BadArgumentsAreInputErrors) {
  const CapMesh c = cap_mesh(4, 2);
  std::vector<std::uint8_t> short_free(c.free.begin(), c.free.end() - 1);
  EXPECT_THROW(fair_vertices(c.mesh, short_free), InputError);
  EXPECT_THROW(fair_vertices(c.mesh, c.free, {.continuity = 3}), InputError);
  EXPECT_THROW(fair_vertices(c.mesh, c.free, {.threads = -1}), InputError);
  Mesh broken = c.mesh;
  broken.triangles.push_back({0, 1, static_cast<std::uint32_t>(broken.positions.size())});
  EXPECT_THROW(fair_vertices(broken, c.free), InputError);
}

}  // namespace
}  // namespace holefill::mesh
