// The triangle-fan hole filler (Firestone, section 2.2.1), extended to
// meshes of several components and made total: whatever the input, the
// output is closed and manifold.
//
// Order of the steps, and why:
//  1. faces with a repeated index and repeated faces are dropped: they cannot
//     be part of a surface, and a repeated face would make its edges
//     non-manifold;
//  2. at an edge in three or more faces two faces are kept (those of the
//     largest pieces, preferring a pair with opposite orientation along the
//     edge); the others are dropped, their holes are filled below;
//  3. mark-and-sweep across edges: each edge-connected component with at
//     least min_component_faces faces is kept, so several genuine pieces
//     survive while hole-spanning faces (attached through vertices only) and
//     debris go;
//  4. every boundary loop is closed by a fan around its centroid. Loops that
//     pass a vertex twice (two holes touching at a point) are split there
//     into simple loops first, so each fan closes one hole and the vertex
//     becomes an ordinary closed fan afterwards;
//  5. now every edge is in exactly two faces; a vertex whose faces still form
//     several fans (bowties, pieces touching at a point) is split into one
//     copy per fan, which makes every vertex link a single cycle.
// Zero-area faces with three distinct vertices of the input are kept: they
// are topologically sound. The fans add none where they can help it: a
// centroid on the line of one of its loop's edges (a loop that is not
// convex, or not planar) would make that fan triangle flat, so the centre is
// then lifted off it (fan_centre); only an edge of zero length, whose every
// triangle is flat, still makes one.
#include <algorithm>
#include <string>

#include "mesh/detail/topo_graph.h"
#include "mesh/mesh.h"

namespace holefill::mesh {
namespace {

using detail::EdgeTable;
using detail::kNone;
using detail::Triangle;

std::vector<Triangle> without_bad_faces(std::span<const Triangle> tris) {
  std::vector<std::pair<Triangle, std::uint32_t>> sorted;
  sorted.reserve(tris.size());
  for (std::uint32_t f = 0; f < tris.size(); ++f) {
    if (detail::has_repeated_index(tris[f])) continue;
    Triangle t = tris[f];
    std::sort(t.begin(), t.end());
    sorted.emplace_back(t, f);
  }
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::uint8_t> keep(tris.size(), 0);
  for (std::size_t i = 0; i < sorted.size(); ++i)
    if (i == 0 || sorted[i].first != sorted[i - 1].first) keep[sorted[i].second] = 1;
  std::vector<Triangle> out;
  out.reserve(sorted.size());
  for (std::size_t f = 0; f < tris.size(); ++f)
    if (keep[f]) out.push_back(tris[f]);
  return out;
}

// Faces grouped by edge connectivity across edges of `min_shared` or more
// occurrences; returns the size of each face's group.
std::vector<std::uint32_t> component_sizes(std::span<const Triangle> tris, const EdgeTable& edges,
                                           std::uint32_t min_shared, std::uint32_t max_shared) {
  DisjointSets sets(tris.size());
  for (std::size_t e = 0; e < edges.edge_count(); ++e) {
    const std::uint32_t n = edges.occurrences(e);
    if (n < min_shared || n > max_shared) continue;
    for (std::uint32_t i = edges.first[e] + 1; i < edges.first[e + 1]; ++i)
      sets.unite(edges.occ[edges.first[e]] / 3, edges.occ[i] / 3);
  }
  std::vector<std::uint32_t> size(tris.size(), 0), root(tris.size());
  for (std::uint32_t f = 0; f < tris.size(); ++f) ++size[root[f] = sets.find(f)];
  std::vector<std::uint32_t> out(tris.size());
  for (std::uint32_t f = 0; f < tris.size(); ++f) out[f] = size[root[f]];
  return out;
}

std::vector<Triangle> keep_faces(std::span<const Triangle> tris, std::span<const std::uint8_t> keep) {
  std::vector<Triangle> out;
  out.reserve(tris.size());
  for (std::size_t f = 0; f < tris.size(); ++f)
    if (keep[f]) out.push_back(tris[f]);
  return out;
}

std::vector<Triangle> without_nonmanifold_edges(std::span<const Triangle> tris, std::size_t vertex_count) {
  const EdgeTable edges = detail::build_edge_table(tris, vertex_count);
  // Pieces joined across manifold edges only: a fin or a second sheet on an
  // edge is usually the smaller one.
  const std::vector<std::uint32_t> piece = component_sizes(tris, edges, 2, 2);
  std::vector<std::uint8_t> alive(tris.size(), 1);
  std::vector<std::uint32_t> live;
  bool any = false;
  for (std::size_t e = 0; e < edges.edge_count(); ++e) {
    if (edges.occurrences(e) < 3) continue;
    live.clear();
    for (std::uint32_t i = edges.first[e]; i < edges.first[e + 1]; ++i)
      if (alive[edges.occ[i] / 3]) live.push_back(edges.occ[i]);
    // Faces dropped at earlier edges only lower the count here.
    if (live.size() < 3) continue;
    any = true;
    std::stable_sort(live.begin(), live.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return piece[a / 3] > piece[b / 3]; });
    auto forward = [&](std::uint32_t o) { return tris[o / 3][o % 3] == edges.lo[e]; };
    std::size_t partner = 1;
    for (std::size_t i = 1; i < live.size(); ++i)
      if (forward(live[i]) != forward(live[0])) {
        partner = i;
        break;
      }
    for (std::size_t i = 1; i < live.size(); ++i)
      if (i != partner) alive[live[i] / 3] = 0;
  }
  if (!any) return {tris.begin(), tris.end()};
  return keep_faces(tris, alive);
}

// The centre of the fan over one loop, given the loop's centroid and the
// first two corners of each fan triangle (the third is the centre): the
// centroid, unless a fan triangle over it would have zero area (it lies on
// the line of a loop edge). Then it is lifted along the fan's normal
// (toward the side the fan faces, so a flat hole gets a shallow cone), or
// failing that along an axis, by 1/16 of the loop's mean edge length, and
// the first of these that leaves no flat triangle is taken: an edge's line
// through the centroid blocks only the offset parallel to it, one that
// misses it a single point. The centroid stays where all four are blocked
// (a contrived loop) or an edge has zero length (no centre helps).
Vec3f fan_centre(Vec3f centroid, std::span<const std::array<Vec3f, 2>> rim) {
  const auto is_sound = [&](const Vec3f& c) {
    for (const auto& r : rim)
      if (detail::has_zero_area(r[0], r[1], c)) return false;
    return true;
  };
  if (is_sound(centroid)) return centroid;
  Vec3f normal{};  // twice the fan's vector area
  double length = 0;
  for (const auto& r : rim) {
    normal += cross(r[1] - r[0], centroid - r[0]);
    length += norm(r[1] - r[0]);
  }
  const float step = static_cast<float>(length / static_cast<double>(rim.size()) / 16.0);
  std::array<Vec3f, 4> directions{Vec3f{}, Vec3f{1, 0, 0}, Vec3f{0, 1, 0}, Vec3f{0, 0, 1}};
  if (norm(normal) > 0) directions[0] = normal / norm(normal);
  for (const Vec3f& d : directions) {
    const Vec3f c = centroid + d * step;
    if (norm(d) > 0 && is_sound(c)) return c;
  }
  return centroid;
}

}  // namespace

FanFillResult fill_fan(const Mesh& mesh, const FanFillOptions& opts) {
  detail::validate_indices(mesh.triangles, mesh.vertex_count(), "fill_fan");
  if (opts.min_component_faces < 1)
    throw InputError("fill_fan: min_component_faces: " + std::to_string(opts.min_component_faces) + " not >= 1");
  const std::size_t nv = mesh.vertex_count();
  FanFillResult result;
  FanFillStats& stats = result.stats;

  std::vector<Triangle> tris = without_bad_faces(mesh.triangles);
  tris = without_nonmanifold_edges(tris, nv);
  {
    const EdgeTable edges = detail::build_edge_table(tris, nv);
    const std::vector<std::uint32_t> size = component_sizes(tris, edges, 2, kNone);
    std::vector<std::uint8_t> keep(tris.size());
    for (std::size_t f = 0; f < tris.size(); ++f) keep[f] = size[f] >= opts.min_component_faces;
    tris = keep_faces(tris, keep);
  }
  stats.removed_faces = mesh.face_count() - tris.size();

  std::vector<Vec3f> positions = mesh.positions;
  {
    const EdgeTable edges = detail::build_edge_table(tris, nv);
    const std::vector<std::uint32_t> fan = detail::corner_fans(tris, edges);
    const detail::BoundaryLoops loops = detail::trace_boundary_loops(tris, edges, fan, nv);
    std::vector<std::array<Vec3f, 2>> rim;
    for (std::size_t l = 0; l < loops.count(); ++l) {
      // Every edge is in at most two faces now, so every fan has two
      // boundary ends or none and every chain closes.
      const std::uint32_t begin = loops.first[l], end = loops.first[l + 1];
      rim.clear();
      const auto centre = static_cast<std::uint32_t>(positions.size());
      for (std::uint32_t s = begin; s < end; ++s) {
        // Against the direction of the boundary edge in its face, so the fan
        // is oriented like its neighbours.
        const std::uint32_t o = edges.occ[edges.first[loops.edges[s]]];
        const Triangle t = tris[o / 3];
        tris.push_back({t[(o % 3 + 1) % 3], t[o % 3], centre});
        rim.push_back({positions[t[(o % 3 + 1) % 3]], positions[t[o % 3]]});
      }
      double sx = 0, sy = 0, sz = 0;
      for (std::uint32_t s = begin; s < end; ++s) {
        const Vec3f p = positions[loops.vertices[s]];
        sx += p.x;
        sy += p.y;
        sz += p.z;
      }
      const double n = end - begin;
      const Vec3f centroid{static_cast<float>(sx / n), static_cast<float>(sy / n), static_cast<float>(sz / n)};
      positions.push_back(fan_centre(centroid, rim));
    }
    stats.filled_holes = loops.count();
    stats.added_vertices = loops.count();
  }

  {
    const EdgeTable edges = detail::build_edge_table(tris, positions.size());
    const std::vector<std::uint32_t> fan = detail::corner_fans(tris, edges);
    std::vector<std::uint32_t> vertex_of_fan(fan.size(), kNone);
    std::vector<std::uint8_t> taken(positions.size(), 0);
    for (std::uint32_t c = 0; c < fan.size(); ++c) {
      std::uint32_t& v = tris[c / 3][c % 3];
      std::uint32_t& assigned = vertex_of_fan[fan[c]];
      if (assigned == kNone) {
        if (!taken[v]) {
          taken[v] = 1;
          assigned = v;
        } else {
          assigned = static_cast<std::uint32_t>(positions.size());
          positions.push_back(positions[v]);
          ++stats.split_vertices;
        }
      }
      v = assigned;
    }
  }

  Mesh filled;
  filled.positions = std::move(positions);
  filled.triangles = std::move(tris);
  result.mesh = compact(filled);
  return result;
}

}  // namespace holefill::mesh
