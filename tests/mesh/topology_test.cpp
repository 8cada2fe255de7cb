#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>
#include <random>
#include <set>

#include "mesh/mesh.h"
#include "mesh/test_meshes.h"

namespace holefill::mesh {
namespace {

using namespace testing;

TEST(TopologyReport, TetrahedronIsClosedGenusZero) {
  const TopologyReport r = topology_report(tetrahedron());
  EXPECT_EQ(r.vertices, 4u);
  EXPECT_EQ(r.edges, 6u);
  EXPECT_EQ(r.faces, 4u);
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.boundary_loops, 0u);
  EXPECT_EQ(r.euler, 2);
  EXPECT_TRUE(r.is_manifold);
  EXPECT_TRUE(r.is_closed);
  EXPECT_EQ(r.genus, 0);
  EXPECT_EQ(r.largest_component_genus, 0);
}

TEST(TopologyReport, CubeIsClosedGenusZero) {
  const TopologyReport r = topology_report(cube());
  EXPECT_EQ(r.vertices, 8u);
  EXPECT_EQ(r.edges, 18u);
  EXPECT_EQ(r.faces, 12u);
  EXPECT_EQ(r.euler, 2);
  EXPECT_TRUE(r.is_closed);
  EXPECT_EQ(r.genus, 0);
  EXPECT_EQ(r.degenerate_faces, 0u);
  EXPECT_EQ(r.duplicate_faces, 0u);
}

TEST(TopologyReport, TorusGridHasGenusOne) {
  const TopologyReport r = topology_report(torus(12, 8));
  EXPECT_EQ(r.vertices, 96u);
  EXPECT_EQ(r.edges, 3u * 96);
  EXPECT_EQ(r.faces, 192u);
  EXPECT_EQ(r.euler, 0);
  EXPECT_TRUE(r.is_closed);
  EXPECT_EQ(r.genus, 1);
}

TEST(TopologyReport, ToriJoinedByTubeHaveGenusTwo) {
  const Mesh m = double_torus(10, 6);
  const TopologyReport r = topology_report(m);
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.euler, -2);
  EXPECT_TRUE(r.is_closed);
  EXPECT_EQ(r.genus, 2);
  EXPECT_TRUE(is_consistently_oriented(m));
}

TEST(TopologyReport, DisjointPiecesAreSeparateComponents) {
  const TopologyReport r = topology_report(merged(merged(tetrahedron(), cube()), torus(8, 5)));
  EXPECT_EQ(r.components, 3u);
  EXPECT_EQ(r.genus, 1);
  EXPECT_EQ(r.largest_component_faces, 80u);
  EXPECT_EQ(r.largest_component_genus, 1);
  EXPECT_EQ(r.euler, 4);
}

TEST(TopologyReport, DiskHasOneBoundaryLoop) {
  const TopologyReport r = topology_report(disk(7));
  EXPECT_EQ(r.boundary_loops, 1u);
  EXPECT_EQ(r.boundary_edges, 7u);
  EXPECT_TRUE(r.is_manifold);
  EXPECT_FALSE(r.is_closed);
  EXPECT_EQ(r.genus, 0);
}

TEST(TopologyReport, AnnulusHasTwoBoundaryLoops) {
  const TopologyReport r = topology_report(annulus(9, 3));
  EXPECT_EQ(r.boundary_loops, 2u);
  EXPECT_EQ(r.boundary_edges, 18u);
  EXPECT_EQ(r.euler, 0);
  EXPECT_EQ(r.genus, 0);
}

TEST(TopologyReport, TrianglesTouchingAtVertexMakeNonManifoldVertex) {
  const TopologyReport r = topology_report(bowtie());
  EXPECT_EQ(r.nonmanifold_vertices, 1u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.boundary_loops, 2u);
  EXPECT_FALSE(r.is_manifold);
  // Split at the shared vertex: two disks.
  EXPECT_EQ(r.split_vertices, 1u);
  EXPECT_EQ(r.genus, 0);
  EXPECT_EQ(r.largest_component_genus, 0);
}

TEST(TopologyReport, ClosedPiecesTouchingAtVertexMakeBowtie) {
  Mesh m = merged(tetrahedron(), tetrahedron());
  for (auto& t : m.triangles)
    for (auto& v : t)
      if (v == 4) v = 0;  // glue the second tetrahedron's vertex 0 onto the first's
  const TopologyReport r = topology_report(m);
  EXPECT_EQ(r.nonmanifold_vertices, 1u);
  EXPECT_EQ(r.isolated_vertices, 1u);
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.components, 1u);
  EXPECT_FALSE(r.is_closed);
}

TEST(TopologyReport, ThreeFacesOnEdgeMakeNonManifoldEdge) {
  const TopologyReport r = topology_report(three_faces_on_edge());
  EXPECT_EQ(r.nonmanifold_edges, 1u);
  EXPECT_EQ(r.nonmanifold_vertices, 2u);  // the edge's ends: not a single fan
  EXPECT_EQ(r.edges, 7u);
  EXPECT_FALSE(r.is_manifold);
  EXPECT_FALSE(r.genus.has_value());
}

TEST(TopologyReport, HolesTouchingAtVertexAreTwoLoops) {
  // Quads (2, 2) and (3, 3) share only grid vertex (3, 3).
  const int nu = 10;
  const auto a = torus_quad_faces(nu, 2, 2), b = torus_quad_faces(nu, 3, 3);
  const std::size_t faces[] = {a[0], a[1], b[0], b[1]};
  const TopologyReport r = topology_report(without_faces(torus(nu, 8), faces));
  EXPECT_EQ(r.boundary_loops, 2u);
  EXPECT_EQ(r.boundary_edges, 8u);
  EXPECT_EQ(r.nonmanifold_vertices, 1u);
  EXPECT_EQ(r.nonmanifold_edges, 0u);
  // Split at the pinched vertex, it is a torus with two holes.
  EXPECT_EQ(r.split_vertices, 1u);
  EXPECT_EQ(r.genus, 1);
}

TEST(TopologyReport, PinchedTorusCountsTheGenusOfTheSplitMesh) {
  // Two tori glued at one vertex: genus 2 once split, through one vertex.
  Mesh m = merged(torus(10, 8), torus(10, 8));
  const std::uint32_t glue = static_cast<std::uint32_t>(torus(10, 8).positions.size());
  for (auto& t : m.triangles)
    for (auto& v : t)
      if (v == glue) v = 0;
  const TopologyReport r = topology_report(m);
  EXPECT_FALSE(r.is_manifold);
  EXPECT_EQ(r.split_vertices, 1u);
  EXPECT_EQ(r.genus, 2);
}

TEST(TopologyReport, HoleInTorusLowersEulerNotGenus) {
  const int nu = 10;
  const auto q = torus_quad_faces(nu, 4, 4);
  const TopologyReport r = topology_report(without_faces(torus(nu, 8), q));
  EXPECT_EQ(r.boundary_loops, 1u);
  EXPECT_EQ(r.euler, -1);
  EXPECT_EQ(r.genus, 1);
}

TEST(TopologyReport, CountsDegenerateAndDuplicateFaces) {
  Mesh m = tetrahedron();
  m.positions.push_back({2, 0, 0});                                                  // 4: collinear with 0 and 1
  m.triangles.push_back({0, 1, 4});                                                  // zero area
  m.triangles.push_back({2, 2, 3});                                                  // repeated index
  m.triangles.push_back(m.triangles[0]);                                             // duplicate
  m.triangles.push_back({m.triangles[1][1], m.triangles[1][0], m.triangles[1][2]});  // duplicate set
  const TopologyReport r = topology_report(m);
  EXPECT_EQ(r.degenerate_faces, 2u);
  EXPECT_EQ(r.duplicate_faces, 2u);
  EXPECT_EQ(r.faces, 8u);
}

TEST(TopologyReport, RepeatedIndexFaceIsNotManifold) {
  Mesh m = tetrahedron();
  m.triangles.push_back({0, 0, 1});
  EXPECT_FALSE(topology_report(m).is_manifold);
}

TEST(TopologyReport, IsolatedVerticesAreCountedApart) {
  Mesh m = cube();
  m.positions.push_back({5, 5, 5});
  m.positions.push_back({6, 5, 5});
  const TopologyReport r = topology_report(m);
  EXPECT_EQ(r.vertices, 8u);
  EXPECT_EQ(r.isolated_vertices, 2u);
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.euler, 2);
}

TEST(TopologyReport, EmptyMeshIsClosedWithNoComponents) {
  const TopologyReport r = topology_report(Mesh{});
  EXPECT_EQ(r.components, 0u);
  EXPECT_TRUE(r.is_closed);
  EXPECT_EQ(r.genus, 0);
  EXPECT_FALSE(r.largest_component_genus.has_value());
}

TEST(TopologyReport, OutOfRangeIndexThrowsNamingFace) {
  Mesh m = tetrahedron();
  m.triangles[2][1] = 4;
  try {
    topology_report(m);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("face 2, corner 1: vertex index 4 >= vertex count 4"), std::string::npos)
        << e.what();
  }
}

// A slow reference: maps for edges, a breadth-first search over the faces
// around each vertex, union-find by relabelling for components.
struct Reference {
  std::size_t edges = 0, boundary_edges = 0, nonmanifold_edges = 0, nonmanifold_vertices = 0, components = 0,
              vertices = 0, duplicate_faces = 0;
};

Reference reference_report(const Mesh& m) {
  Reference ref;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::size_t>> edge_faces;
  for (std::size_t f = 0; f < m.face_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      auto a = m.triangles[f][k], b = m.triangles[f][(k + 1) % 3];
      if (a != b) edge_faces[{std::min(a, b), std::max(a, b)}].push_back(f);
    }
  ref.edges = edge_faces.size();
  std::set<std::uint32_t> bad;
  for (const auto& [e, fs] : edge_faces) {
    if (fs.size() == 1) ++ref.boundary_edges;
    if (fs.size() >= 3) {
      ++ref.nonmanifold_edges;
      bad.insert(e.first);
      bad.insert(e.second);
    }
  }
  std::set<std::uint32_t> used;
  for (const auto& t : m.triangles) {
    used.insert(t.begin(), t.end());
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) bad.insert(t.begin(), t.end());
  }
  ref.vertices = used.size();
  for (std::uint32_t v : used) {
    std::vector<std::size_t> around;
    for (std::size_t f = 0; f < m.face_count(); ++f)
      if (std::count(m.triangles[f].begin(), m.triangles[f].end(), v)) around.push_back(f);
    std::set<std::size_t> seen{around[0]};
    std::vector<std::size_t> todo{around[0]};
    while (!todo.empty()) {
      const std::size_t f = todo.back();
      todo.pop_back();
      for (std::uint32_t w : m.triangles[f]) {
        if (w == v) continue;
        const auto& fs = edge_faces[{std::min(v, w), std::max(v, w)}];
        if (fs.size() != 2) continue;
        for (std::size_t g : fs)
          if (seen.insert(g).second) todo.push_back(g);
      }
    }
    if (seen.size() != around.size()) bad.insert(v);
  }
  ref.nonmanifold_vertices = bad.size();
  std::vector<std::uint32_t> label(m.vertex_count());
  for (std::uint32_t v = 0; v < label.size(); ++v) label[v] = v;
  for (bool changed = true; changed;) {
    changed = false;
    for (const auto& t : m.triangles) {
      const auto low = std::min({label[t[0]], label[t[1]], label[t[2]]});
      for (auto v : t)
        if (label[v] != low) label[v] = low, changed = true;
    }
  }
  std::set<std::uint32_t> comps;
  for (std::uint32_t v : used) comps.insert(label[v]);
  ref.components = comps.size();
  std::set<std::array<std::uint32_t, 3>> distinct;
  for (auto t : m.triangles) {
    std::sort(t.begin(), t.end());
    if (!distinct.insert(t).second) ++ref.duplicate_faces;
  }
  return ref;
}

TEST(TopologyReport, MatchesSlowReferenceOnRandomSoups) {
  std::mt19937 rng(1234);
  for (int trial = 0; trial < 200; ++trial) {
    Mesh m;
    const int nv = 4 + trial % 9;
    for (int v = 0; v < nv; ++v) m.positions.push_back({float(v), float(v * v % 7), float(v % 3)});
    std::uniform_int_distribution<std::uint32_t> pick(0, nv - 1);
    const int nf = 1 + trial % 17;
    // Few vertices and up to 16 faces: repeated faces, in any order, are common.
    for (int f = 0; f < nf; ++f) m.triangles.push_back({pick(rng), pick(rng), pick(rng)});
    const TopologyReport r = topology_report(m);
    const Reference ref = reference_report(m);
    SCOPED_TRACE(trial);
    EXPECT_EQ(r.vertices, ref.vertices);
    EXPECT_EQ(r.edges, ref.edges);
    EXPECT_EQ(r.boundary_edges, ref.boundary_edges);
    EXPECT_EQ(r.nonmanifold_edges, ref.nonmanifold_edges);
    EXPECT_EQ(r.nonmanifold_vertices, ref.nonmanifold_vertices);
    EXPECT_EQ(r.components, ref.components);
    EXPECT_EQ(r.duplicate_faces, ref.duplicate_faces);
  }
}

TEST(Compact, DropsUnreferencedVerticesKeepingOrder) {
  Mesh m;
  m.positions = {{0, 0, 0}, {9, 9, 9}, {1, 0, 0}, {0, 1, 0}, {8, 8, 8}};
  m.triangles = {{0, 2, 3}, {3, 2, 0}};
  const Mesh c = compact(m);
  ASSERT_EQ(c.vertex_count(), 3u);
  EXPECT_EQ(c.positions[1], (Vec3f{1, 0, 0}));
  EXPECT_EQ(c.triangles[0], (std::array<std::uint32_t, 3>{0, 1, 2}));
  EXPECT_EQ(c.triangles[1], (std::array<std::uint32_t, 3>{2, 1, 0}));
}

TEST(Compact, OutOfRangeIndexThrows) {
  Mesh m = tetrahedron();
  m.triangles[0][0] = 17;
  EXPECT_THROW(compact(m), InputError);
}

}  // namespace
}  // namespace holefill::mesh
