#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <numeric>
#include <random>
#include <set>

#include "io/io.h"
#include "mesh/mesh.h"
#include "mesh/test_meshes.h"

namespace holefill::mesh {
namespace {

using namespace testing;

// The filler's promise, checked on every result.
void expect_closed_manifold(const Mesh& m) {
  const TopologyReport r = topology_report(m);
  EXPECT_TRUE(r.is_closed);
  EXPECT_TRUE(r.is_manifold);
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  EXPECT_EQ(r.nonmanifold_vertices, 0u);
  EXPECT_EQ(r.isolated_vertices, 0u);
  EXPECT_EQ(r.duplicate_faces, 0u);
}

// Faces of the torus grid quads around grid vertex (i, j): a disk-like patch.
std::vector<std::size_t> patch_faces(int nu, int i, int j, int radius) {
  std::vector<std::size_t> faces;
  for (int dj = -radius; dj < radius; ++dj)
    for (int di = -radius; di < radius; ++di) {
      const auto q = torus_quad_faces(nu, i + di, j + dj);
      faces.insert(faces.end(), q.begin(), q.end());
    }
  return faces;
}

TEST(FillFan, ClosedMeshIsUnchanged) {
  const Mesh m = torus(9, 7);
  const FanFillResult r = fill_fan(m);
  EXPECT_EQ(r.mesh.positions, m.positions);
  EXPECT_EQ(r.mesh.triangles, m.triangles);
  EXPECT_EQ(r.stats.removed_faces, 0u);
  EXPECT_EQ(r.stats.filled_holes, 0u);
  EXPECT_EQ(r.stats.added_vertices, 0u);
  EXPECT_EQ(r.stats.split_vertices, 0u);
}

TEST(FillFan, DiskBecomesSphere) {
  const FanFillResult r = fill_fan(disk(8), {.min_component_faces = 1});
  expect_closed_manifold(r.mesh);
  EXPECT_EQ(topology_report(r.mesh).genus, 0);
  EXPECT_EQ(r.stats.filled_holes, 1u);
  EXPECT_EQ(r.stats.added_vertices, 1u);
  EXPECT_EQ(r.mesh.face_count(), 16u);
  EXPECT_TRUE(is_consistently_oriented(r.mesh));
}

TEST(FillFan, AnnulusGetsTwoCaps) {
  const FanFillResult r = fill_fan(annulus(10, 2));
  expect_closed_manifold(r.mesh);
  EXPECT_EQ(topology_report(r.mesh).genus, 0);
  EXPECT_EQ(r.stats.filled_holes, 2u);
  EXPECT_TRUE(is_consistently_oriented(r.mesh));
}

TEST(FillFan, FillingPatchHoleRestoresTorusGenus) {
  const int nu = 16, nv = 10;
  const auto faces = patch_faces(nu, 8, 5, 2);
  const Mesh holed = without_faces(torus(nu, nv), faces);
  ASSERT_EQ(topology_report(holed).boundary_loops, 1u);
  const FanFillResult r = fill_fan(holed);
  expect_closed_manifold(r.mesh);
  const TopologyReport after = topology_report(r.mesh);
  EXPECT_EQ(after.genus, 1);
  EXPECT_EQ(after.components, 1u);
  EXPECT_EQ(r.stats.filled_holes, 1u);
  EXPECT_EQ(r.stats.removed_faces, 0u);
  EXPECT_EQ(r.mesh.vertex_count(), std::size_t(nu * nv) - 9 + 1);  // 3x3 inner vertices gone
  EXPECT_TRUE(is_consistently_oriented(r.mesh));
}

TEST(FillFan, RandomPunchedHolesRestoreGenus) {
  for (unsigned seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE(seed);
    const int nu = 24, nv = 16;
    const Mesh closed = seed % 2 ? torus(nu, nv) : double_torus(nu, nv);
    const std::int64_t genus = seed % 2 ? 1 : 2;
    std::mt19937 rng(seed);
    // Faces of a few random quads plus a few random single faces; too few to
    // cut a handle (that needs a ring of at least min(nu, nv) quads).
    std::set<std::size_t> drop;
    std::uniform_int_distribution<int> pu(0, nu - 1), pv(0, nv - 1);
    for (int k = 0; k < 5; ++k) {
      const auto q = torus_quad_faces(nu, pu(rng), pv(rng));
      drop.insert(q.begin(), q.end());
    }
    std::uniform_int_distribution<std::size_t> pf(0, 2 * std::size_t(nu) * nv - 1);
    for (int k = 0; k < 6; ++k) drop.insert(pf(rng));
    const std::vector<std::size_t> faces(drop.begin(), drop.end());
    const Mesh holed = without_faces(closed, faces);
    ASSERT_GT(topology_report(holed).boundary_loops, 0u);
    const FanFillResult r = fill_fan(holed);
    expect_closed_manifold(r.mesh);
    const TopologyReport after = topology_report(r.mesh);
    EXPECT_EQ(after.genus, genus);
    EXPECT_EQ(after.components, 1u);
    EXPECT_TRUE(is_consistently_oriented(r.mesh));
  }
}

TEST(FillFan, HoleSpanningFaceIsRemoved) {
  const int nu = 16, nv = 10;
  Mesh m = without_faces(torus(nu, nv), patch_faces(nu, 8, 5, 1));
  // A face across the hole between three of its rim corners: it shares only
  // vertices with the surface.
  auto id = [&](int i, int j) { return std::uint32_t(j * nu + i); };
  m.triangles.push_back({id(7, 4), id(9, 4), id(9, 6)});
  ASSERT_FALSE(topology_report(m).is_manifold);
  const FanFillResult r = fill_fan(m);
  expect_closed_manifold(r.mesh);
  EXPECT_EQ(topology_report(r.mesh).genus, 1);
  EXPECT_EQ(r.stats.removed_faces, 1u);
  EXPECT_EQ(r.stats.filled_holes, 1u);
  EXPECT_EQ(r.stats.split_vertices, 0u);
}

TEST(FillFan, TouchingHolesAreFilledSeparately) {
  const int nu = 10;
  const auto a = torus_quad_faces(nu, 2, 2), b = torus_quad_faces(nu, 3, 3);
  const std::size_t faces[] = {a[0], a[1], b[0], b[1]};
  const FanFillResult r = fill_fan(without_faces(torus(nu, 8), faces));
  expect_closed_manifold(r.mesh);
  EXPECT_EQ(topology_report(r.mesh).genus, 1);
  EXPECT_EQ(r.stats.filled_holes, 2u);
  EXPECT_EQ(r.stats.split_vertices, 0u);
  EXPECT_TRUE(is_consistently_oriented(r.mesh));
}

TEST(FillFan, TwoHoledToriAreBothKept) {
  const int nu = 12, nv = 8;
  const auto q = patch_faces(nu, 5, 4, 1);
  const Mesh a = without_faces(torus(nu, nv), q);
  const Mesh b = without_faces(torus(nu, nv, {10, 0, 0}), q);
  const FanFillResult r = fill_fan(merged(a, b));
  expect_closed_manifold(r.mesh);
  const TopologyReport after = topology_report(r.mesh);
  EXPECT_EQ(after.components, 2u);
  EXPECT_EQ(after.genus, 2);
  EXPECT_EQ(after.largest_component_genus, 1);
  EXPECT_EQ(r.stats.filled_holes, 2u);
  EXPECT_EQ(r.stats.removed_faces, 0u);
}

TEST(FillFan, SmallDebrisIsDropped) {
  const Mesh m = merged(torus(12, 8), merged(disk(5), bowtie()));
  const FanFillResult r = fill_fan(m, {.min_component_faces = 6});
  expect_closed_manifold(r.mesh);
  const TopologyReport after = topology_report(r.mesh);
  EXPECT_EQ(after.components, 1u);
  EXPECT_EQ(after.genus, 1);
  EXPECT_EQ(r.stats.removed_faces, 7u);
  EXPECT_EQ(r.mesh.face_count(), 192u);
}

TEST(FillFan, BowtieSplitsIntoTwoSpheres) {
  const FanFillResult r = fill_fan(bowtie(), {.min_component_faces = 1});
  expect_closed_manifold(r.mesh);
  const TopologyReport after = topology_report(r.mesh);
  EXPECT_EQ(after.components, 2u);
  EXPECT_EQ(after.genus, 0);
  EXPECT_EQ(r.stats.filled_holes, 2u);
  EXPECT_EQ(r.stats.split_vertices, 1u);
  EXPECT_TRUE(is_consistently_oriented(r.mesh));
}

TEST(FillFan, ClosedPiecesTouchingAtVertexAreSeparated) {
  Mesh m = merged(cube(), cube());
  for (auto& t : m.triangles)
    for (auto& v : t)
      if (v == 8) v = 7;  // the second cube's corner 0 onto the first's corner 7
  const FanFillResult r = fill_fan(m, {.min_component_faces = 12});
  expect_closed_manifold(r.mesh);
  EXPECT_EQ(topology_report(r.mesh).components, 2u);
  EXPECT_EQ(r.stats.split_vertices, 1u);
  EXPECT_EQ(r.stats.filled_holes, 0u);
  EXPECT_EQ(r.mesh.vertex_count(), 16u);
}

TEST(FillFan, NonManifoldEdgeIsResolved) {
  const FanFillResult r = fill_fan(three_faces_on_edge(), {.min_component_faces = 1});
  expect_closed_manifold(r.mesh);
  EXPECT_EQ(topology_report(r.mesh).genus, 0);
  EXPECT_EQ(r.stats.removed_faces, 1u);
}

TEST(FillFan, FinOnClosedSurfaceIsDropped) {
  Mesh m = torus(10, 6);
  // A third face on the edge between grid vertices 0 and 1.
  m.positions.push_back({0, 0, 5});
  m.triangles.push_back({0, 1, std::uint32_t(m.vertex_count() - 1)});
  const FanFillResult r = fill_fan(m, {.min_component_faces = 1});
  expect_closed_manifold(r.mesh);
  EXPECT_EQ(r.mesh.triangles, torus(10, 6).triangles);
  EXPECT_EQ(r.stats.removed_faces, 1u);
}

TEST(FillFan, DegenerateAndDuplicateFacesAreDropped) {
  Mesh m = torus(10, 6);
  m.triangles.push_back({3, 3, 4});
  m.triangles.push_back(m.triangles[5]);
  const FanFillResult r = fill_fan(m);
  expect_closed_manifold(r.mesh);
  EXPECT_EQ(r.stats.removed_faces, 2u);
  EXPECT_EQ(r.mesh.face_count(), 120u);
}

// A cone over a planar, non-convex loop whose centroid, (1/3, 0, 0), lies
// on the line of its first edge: a fan around the centroid would have a
// flat triangle there. The fan's centre leaves the loop's plane instead, on
// the side the fan faces (away from the apex), and no face is flat.
TEST(FillFan, HoleWhoseCentroidIsOnAnEdgeLineGetsNoFlatTriangle) {
  Mesh m;
  m.positions = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {-1, 1, 0}, {-1, -1, 0}, {0, -1, 0}, {0.5f, 0.25f, 1}};
  for (std::uint32_t i = 0; i < 6; ++i) m.triangles.push_back({i, (i + 1) % 6, 6});
  ASSERT_EQ(topology_report(m).degenerate_faces, 0u);
  ASSERT_EQ(topology_report(m).boundary_loops, 1u);
  const FanFillResult r = fill_fan(m, {.min_component_faces = 1});
  expect_closed_manifold(r.mesh);
  const TopologyReport report = topology_report(r.mesh);
  EXPECT_EQ(report.degenerate_faces, 0u);
  EXPECT_EQ(report.genus, 0);
  EXPECT_EQ(r.stats.added_vertices, 1u);
  EXPECT_TRUE(is_consistently_oriented(r.mesh));
  ASSERT_EQ(r.mesh.positions.size(), 8u);
  const auto below =
      std::count_if(r.mesh.positions.begin(), r.mesh.positions.end(), [](const Vec3f& p) { return p.z < 0; });
  EXPECT_EQ(below, 1);
}

TEST(FillFan, RandomSoupsBecomeClosedManifolds) {
  std::mt19937 rng(99);
  for (int trial = 0; trial < 300; ++trial) {
    SCOPED_TRACE(trial);
    Mesh m;
    const int nv = 4 + trial % 11;
    std::uniform_real_distribution<float> coord(-1, 1);
    for (int v = 0; v < nv; ++v) m.positions.push_back({coord(rng), coord(rng), coord(rng)});
    std::uniform_int_distribution<std::uint32_t> pick(0, nv - 1);
    const int nf = 1 + trial % 23;
    for (int f = 0; f < nf; ++f) m.triangles.push_back({pick(rng), pick(rng), pick(rng)});
    const FanFillResult r = fill_fan(m, {.min_component_faces = 1});
    expect_closed_manifold(r.mesh);
  }
}

TEST(FillFan, ZeroMinComponentFacesThrows) {
  EXPECT_THROW(fill_fan(tetrahedron(), {.min_component_faces = 0}), InputError);
}

TEST(FillFan, OutOfRangeIndexThrows) {
  Mesh m = tetrahedron();
  m.triangles[3][2] = 99;
  EXPECT_THROW(fill_fan(m), InputError);
}

TEST(FillFan, BunnyBecomesClosedManifold) {
  const std::filesystem::path path = std::filesystem::path(HOLEFILL_DATA_DIR) / "bunny/reconstruction/bun_zipper.ply";
  const Mesh bunny = io::read_mesh(path);
  // Baseline of the zippered bunny: manifold, genus 0, five holes in its base.
  const TopologyReport before = topology_report(bunny);
  EXPECT_EQ(before.faces, 69451u);
  EXPECT_EQ(before.isolated_vertices, 1113u);
  EXPECT_EQ(before.boundary_loops, 5u);
  EXPECT_EQ(before.boundary_edges, 223u);
  EXPECT_EQ(before.genus, 0);
  const FanFillResult r = fill_fan(bunny);
  expect_closed_manifold(r.mesh);
  const TopologyReport after = topology_report(r.mesh);
  EXPECT_EQ(r.stats.removed_faces, 0u);
  EXPECT_EQ(r.stats.filled_holes, 5u);
  EXPECT_EQ(r.mesh.face_count(), 69451u + 223u);
  EXPECT_EQ(after.components, 1u);
  EXPECT_EQ(after.genus, 0);
  EXPECT_EQ(after.degenerate_faces, 0u);
}

}  // namespace
}  // namespace holefill::mesh
