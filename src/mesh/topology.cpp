// The topology report, and the edge table, corner fans and boundary loops
// it shares with the triangle-fan filler (detail/topo_graph.h).
#include <algorithm>
#include <array>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "mesh/detail/topo_graph.h"
#include "mesh/mesh.h"

namespace holefill::mesh {
namespace detail {

void validate_indices(std::span<const Triangle> tris, std::size_t vertex_count, std::string_view where) {
  // Occurrence and corner ids are 3 * face + k in 32 bits.
  if (tris.size() > (std::numeric_limits<std::uint32_t>::max() - 3) / 3 ||
      vertex_count >= std::numeric_limits<std::uint32_t>::max())
    throw InputError(std::string(where) + ": mesh too large (" + std::to_string(tris.size()) + " faces, " +
                     std::to_string(vertex_count) + " vertices)");
  for (std::size_t f = 0; f < tris.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if (tris[f][k] >= vertex_count)
        throw InputError(std::string(where) + ": face " + std::to_string(f) + ", corner " + std::to_string(k) +
                         ": vertex index " + std::to_string(tris[f][k]) + " >= vertex count " +
                         std::to_string(vertex_count));
}

EdgeKeys sort_edge_keys(std::span<const Triangle> tris, std::size_t vertex_count) {
  // Counting sort by the lower endpoint keeps this linear and cache friendly;
  // the per-vertex buckets are as small as the vertex valences.
  EdgeKeys out;
  std::vector<std::uint32_t>& start = out.start;
  start.assign(vertex_count + 1, 0);
  for (const Triangle& t : tris)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a != b) ++start[std::min(a, b) + 1];
    }
  for (std::size_t v = 0; v < vertex_count; ++v) start[v + 1] += start[v];
  std::vector<std::uint64_t>& keys = out.keys;
  keys.resize(start[vertex_count]);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < tris.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = tris[f][k], b = tris[f][(k + 1) % 3];
        if (a == b) continue;
        keys[fill[std::min(a, b)]++] = (std::uint64_t{std::max(a, b)} << 32) | static_cast<std::uint32_t>(3 * f + k);
      }
  }
  // Each bucket sorted and its distinct edges counted, in parallel.
  out.edge_first.assign(vertex_count + 1, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertex_count, 4096), [&](const auto& range) {
    for (std::size_t v = range.begin(); v < range.end(); ++v) {
      std::sort(keys.begin() + start[v], keys.begin() + start[v + 1]);
      std::uint32_t distinct = 0;
      for (std::uint32_t i = start[v]; i < start[v + 1]; ++i)
        distinct += i == start[v] || EdgeKeys::higher(keys[i - 1]) != EdgeKeys::higher(keys[i]);
      out.edge_first[v + 1] = distinct;
    }
  });
  for (std::size_t v = 0; v < vertex_count; ++v) out.edge_first[v + 1] += out.edge_first[v];
  return out;
}

EdgeTable build_edge_table(EdgeKeys sorted) {
  // Each vertex's edges written from the running count (the same table as
  // one pass in vertex order).
  const std::vector<std::uint32_t>& start = sorted.start;
  const std::vector<std::uint64_t>& keys = sorted.keys;
  const std::size_t vertex_count = start.size() - 1;
  EdgeTable table;
  table.occ.resize(keys.size());
  table.first.resize(sorted.edge_count() + std::size_t{1});
  table.lo.resize(sorted.edge_count());
  table.hi.resize(sorted.edge_count());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertex_count, 4096), [&](const auto& range) {
    std::uint32_t e = sorted.edge_first[range.begin()];
    sorted.for_each_edge(range.begin(), range.end(),
                         [&](std::uint32_t v, std::uint32_t h, std::uint32_t i0, std::uint32_t i1) {
                           table.lo[e] = v;
                           table.hi[e] = h;
                           table.first[e] = i0;
                           ++e;
                           for (std::uint32_t i = i0; i < i1; ++i) table.occ[i] = EdgeKeys::occurrence(keys[i]);
                         });
  });
  table.first.back() = static_cast<std::uint32_t>(keys.size());
  return table;
}

EdgeTable build_edge_table(std::span<const Triangle> tris, std::size_t vertex_count) {
  return build_edge_table(sort_edge_keys(tris, vertex_count));
}

std::vector<std::uint32_t> corner_fans(std::span<const Triangle> tris, const EdgeTable& edges) {
  DisjointSets sets(3 * tris.size());
  for (std::size_t e = 0; e < edges.edge_count(); ++e) {
    if (edges.occurrences(e) != 2) continue;
    const std::uint32_t o1 = edges.occ[edges.first[e]], o2 = edges.occ[edges.first[e] + 1];
    sets.unite(corner_at(tris, o1, edges.lo[e]), corner_at(tris, o2, edges.lo[e]));
    sets.unite(corner_at(tris, o1, edges.hi[e]), corner_at(tris, o2, edges.hi[e]));
  }
  std::vector<std::uint32_t> root(3 * tris.size());
  for (std::size_t c = 0; c < root.size(); ++c) root[c] = sets.find(static_cast<std::uint32_t>(c));
  return root;
}

namespace {

struct EndKey {
  std::uint32_t vertex, fan, end;  // end = 2 * boundary index + side (0 at lo, 1 at hi)
  friend bool operator<(const EndKey& a, const EndKey& b) {
    if (a.vertex != b.vertex) return a.vertex < b.vertex;
    if (a.fan != b.fan) return a.fan < b.fan;
    return a.end < b.end;
  }
};

}  // namespace

BoundaryLoops trace_boundary_loops(std::span<const Triangle> tris, const EdgeTable& edges,
                                   std::span<const std::uint32_t> fan_root, std::size_t vertex_count) {
  std::vector<std::uint32_t> boundary;  // edge ids of the boundary edges
  for (std::size_t e = 0; e < edges.edge_count(); ++e)
    if (edges.occurrences(e) == 1) boundary.push_back(static_cast<std::uint32_t>(e));
  auto end_vertex = [&](std::uint32_t end) {
    const std::uint32_t e = boundary[end / 2];
    return end % 2 == 0 ? edges.lo[e] : edges.hi[e];
  };

  std::vector<EndKey> ends(2 * boundary.size());
  for (std::uint32_t i = 0; i < ends.size(); ++i) {
    const std::uint32_t v = end_vertex(i);
    const std::uint32_t o = edges.occ[edges.first[boundary[i / 2]]];
    ends[i] = {v, fan_root[corner_at(tris, o, v)], i};
  }
  std::sort(ends.begin(), ends.end());
  std::vector<std::uint32_t> mate(ends.size(), kNone);
  std::vector<std::uint32_t> leftover;
  for (std::size_t i = 0; i < ends.size();) {
    std::size_t j = i;
    leftover.clear();
    while (j < ends.size() && ends[j].vertex == ends[i].vertex) {
      std::size_t k = j;
      while (k < ends.size() && ends[k].vertex == ends[j].vertex && ends[k].fan == ends[j].fan) ++k;
      // A fan that is a path has exactly two ends: the boundary comes in on
      // one side of it and leaves on the other.
      std::size_t m = j;
      for (; m + 1 < k; m += 2) {
        mate[ends[m].end] = ends[m + 1].end;
        mate[ends[m + 1].end] = ends[m].end;
      }
      if (m < k) leftover.push_back(ends[m].end);
      j = k;
    }
    for (std::size_t m = 0; m + 1 < leftover.size(); m += 2) {
      mate[leftover[m]] = leftover[m + 1];
      mate[leftover[m + 1]] = leftover[m];
    }
    i = j;
  }

  BoundaryLoops loops;
  loops.first.push_back(0);
  std::vector<std::uint8_t> visited(boundary.size(), 0);
  auto close_loop = [&](bool closed) {
    loops.first.push_back(static_cast<std::uint32_t>(loops.edges.size()));
    loops.is_closed.push_back(closed ? 1 : 0);
  };

  // Open chains first, each from one of its dangling ends, so that what
  // remains is a set of closed walks.
  for (std::uint32_t start = 0; start < mate.size(); ++start) {
    if (mate[start] != kNone || visited[start / 2]) continue;
    std::uint32_t end = start;
    while (true) {
      const std::uint32_t b = end / 2;
      visited[b] = 1;
      loops.vertices.push_back(end_vertex(end));
      loops.edges.push_back(boundary[b]);
      const std::uint32_t next = mate[end ^ 1u];
      if (next == kNone) break;
      end = next;
    }
    close_loop(false);
  }

  // Closed walks, split into simple loops with a stack: arriving at a vertex
  // already on the stack closes the loop from its first visit.
  std::vector<std::uint32_t> stack_pos(vertex_count, kNone);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> stack;  // (vertex, edge leaving it)
  auto emit = [&](std::size_t from) {
    for (std::size_t s = from; s < stack.size(); ++s) {
      loops.vertices.push_back(stack[s].first);
      loops.edges.push_back(stack[s].second);
      stack_pos[stack[s].first] = kNone;
    }
    stack.resize(from);
    close_loop(true);
  };
  for (std::uint32_t b0 = 0; b0 < boundary.size(); ++b0) {
    if (visited[b0]) continue;
    std::uint32_t end = 2 * b0;
    do {
      const std::uint32_t b = end / 2;
      visited[b] = 1;
      const std::uint32_t v = end_vertex(end);
      if (stack_pos[v] != kNone) emit(stack_pos[v]);
      stack_pos[v] = static_cast<std::uint32_t>(stack.size());
      stack.emplace_back(v, boundary[b]);
      end = mate[end ^ 1u];
    } while (end != 2 * b0);
    emit(0);
  }
  return loops;
}

}  // namespace detail

namespace {

// Faces with the same three vertices as an earlier face, in any order, in
// O(F): two such faces share every edge, so each group is found at the edge
// between its two lowest vertices, among that edge's (usually two)
// occurrences. Faces that repeat a vertex have no such edge and are sorted
// apart (there are few).
std::size_t count_duplicate_faces(std::span<const detail::Triangle> tris, const detail::EdgeKeys& edges) {
  using detail::EdgeKeys;
  using detail::Triangle;
  auto sorted = [](Triangle t) {
    std::sort(t.begin(), t.end());
    return t;
  };
  // Edge by edge, in parallel (a count: the same in any order).
  std::size_t duplicates = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, edges.start.size() - 1, 4096), std::size_t{0},
      [&](const tbb::blocked_range<std::size_t>& range, std::size_t n) {
        std::vector<std::uint32_t> thirds;
        edges.for_each_edge(range.begin(), range.end(),
                            [&](std::uint32_t lo, std::uint32_t hi, std::uint32_t i0, std::uint32_t i1) {
                              if (i1 - i0 < 2) return;
                              thirds.clear();
                              for (std::uint32_t i = i0; i < i1; ++i) {
                                const Triangle t = sorted(tris[EdgeKeys::occurrence(edges.keys[i]) / 3]);
                                if (t[0] == lo && t[1] == hi && t[1] != t[2]) thirds.push_back(t[2]);
                              }
                              // A face lists this edge once: its occurrences are distinct faces.
                              std::sort(thirds.begin(), thirds.end());
                              for (std::size_t k = 1; k < thirds.size(); ++k) n += thirds[k] == thirds[k - 1];
                            });
        return n;
      },
      std::plus<>());
  std::vector<Triangle> repeated;
  for (const Triangle& t : tris)
    if (detail::has_repeated_index(t)) repeated.push_back(sorted(t));
  std::sort(repeated.begin(), repeated.end());
  for (std::size_t k = 1; k < repeated.size(); ++k) duplicates += repeated[k] == repeated[k - 1];
  return duplicates;
}

}  // namespace

VertexCorners vertex_corners(std::span<const std::array<std::uint32_t, 3>> triangles, std::size_t vertex_count) {
  VertexCorners out;
  out.first.assign(vertex_count + 1, 0);
  for (const auto& t : triangles)
    for (const std::uint32_t v : t) ++out.first[v + 1];
  for (std::size_t v = 0; v < vertex_count; ++v) out.first[v + 1] += out.first[v];
  out.corners.resize(3 * triangles.size());
  std::vector<std::uint32_t> at(out.first.begin(), out.first.end() - 1);
  for (std::uint32_t c = 0; c < out.corners.size(); ++c) out.corners[at[triangles[c / 3][c % 3]]++] = c;
  return out;
}

namespace {

// Whether the corners at some vertex form more than one fan, for a mesh in
// which every edge lies in exactly two faces and no face repeats a vertex.
// There the faces round a vertex v form cycles: the edge from v to each
// other vertex x lies in two of them, so from a face, x leads to exactly
// one next face. Walking one cycle from v's first corner, v is one fan iff
// the cycle takes all its corners; vertices in parallel. (corner_fans
// answers the same for any mesh, with a union of every corner.)
bool has_pinched_vertex(std::span<const detail::Triangle> tris, std::size_t vertex_count) {
  const VertexCorners around = vertex_corners(tris, vertex_count);
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, vertex_count, 4096), false,
      [&](const tbb::blocked_range<std::size_t>& range, bool pinched) {
        std::vector<std::array<std::uint32_t, 2>> others;  // per corner at v: its face's other two vertices
        for (std::size_t v = range.begin(); v < range.end() && !pinched; ++v) {
          const std::size_t k = around.of(v).size();
          if (k < 2) continue;
          others.clear();
          for (const std::uint32_t c : around.of(v)) {
            const std::uint32_t f = c / 3, j = c % 3;
            others.push_back({tris[f][(j + 1) % 3], tris[f][(j + 2) % 3]});
          }
          const std::uint32_t start = others[0][0];
          std::uint32_t x = others[0][1];
          std::size_t at = 0, steps = 1;
          while (x != start && steps <= k) {
            std::size_t next = at;
            for (std::size_t j = 0; j < k; ++j)
              if (j != at && (others[j][0] == x || others[j][1] == x)) {
                next = j;
                break;
              }
            if (next == at) break;  // no face across v-x: not such a mesh; count it pinched
            x = others[next][0] == x ? others[next][1] : others[next][0];
            at = next;
            ++steps;
          }
          pinched = x != start || steps != k;
        }
        return pinched;
      },
      [](bool a, bool b) { return a || b; });
}

}  // namespace

TopologyReport topology_report(const Mesh& mesh) {
  using detail::Triangle;
  const std::span<const Triangle> tris(mesh.triangles);
  const std::size_t nv = mesh.vertex_count();
  detail::validate_indices(tris, nv, "topology_report");

  TopologyReport report;
  report.faces = tris.size();
  std::size_t repeated_index_faces = 0;
  std::vector<std::uint8_t> referenced(nv, 0), nonmanifold(nv, 0);
  for (const Triangle& t : tris) {
    for (std::uint32_t v : t) referenced[v] = 1;
    if (detail::has_repeated_index(t)) {
      // A face that visits a vertex twice cannot be part of a surface.
      ++report.degenerate_faces;
      ++repeated_index_faces;
      for (std::uint32_t v : t) nonmanifold[v] = 1;
      continue;
    }
    if (detail::has_zero_area(mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]))
      ++report.degenerate_faces;
  }
  for (std::size_t v = 0; v < nv; ++v) report.vertices += referenced[v];
  report.isolated_vertices = nv - report.vertices;

  // The counts need only the sorted edge keys; the edge table, which would
  // be held beside them, is made only for a mesh with a boundary, a
  // non-manifold edge or a pinched vertex.
  detail::EdgeKeys keys = detail::sort_edge_keys(tris, nv);
  report.duplicate_faces = count_duplicate_faces(tris, keys);
  report.edges = keys.edge_count();
  keys.for_each_edge(0, nv, [&](std::uint32_t lo, std::uint32_t hi, std::uint32_t i0, std::uint32_t i1) {
    if (i1 - i0 == 1) ++report.boundary_edges;
    if (i1 - i0 >= 3) {
      ++report.nonmanifold_edges;
      nonmanifold[lo] = nonmanifold[hi] = 1;
    }
  });
  std::vector<std::uint32_t> edges_from(nv);  // edges by lower endpoint
  for (std::size_t v = 0; v < nv; ++v) edges_from[v] = keys.edge_first[v + 1] - keys.edge_first[v];
  // A closed mesh, every edge in two faces, whose vertices are each one fan
  // (what extraction makes) has no boundary to trace and no corner fans to
  // split: the corners' union is skipped.
  const bool closed_edges = report.boundary_edges == 0 && report.nonmanifold_edges == 0 && repeated_index_faces == 0;
  std::vector<std::uint32_t> fan;
  detail::BoundaryLoops loops;
  std::optional<detail::EdgeTable> edges;
  if (!closed_edges) {
    edges = detail::build_edge_table(std::move(keys));
  } else {
    keys = {};
    if (has_pinched_vertex(tris, nv)) edges = detail::build_edge_table(tris, nv);
  }
  if (edges) {
    fan = detail::corner_fans(tris, *edges);
    std::vector<std::uint32_t> fans_at(nv, 0);
    for (std::uint32_t c = 0; c < fan.size(); ++c)
      if (fan[c] == c && ++fans_at[tris[c / 3][c % 3]] > 1) nonmanifold[tris[c / 3][c % 3]] = 1;
    loops = detail::trace_boundary_loops(tris, *edges, fan, nv);
    edges.reset();
  }
  for (std::size_t v = 0; v < nv; ++v) report.nonmanifold_vertices += nonmanifold[v];
  report.boundary_loops = loops.count();

  // Components through shared vertices, numbered in order of first face.
  DisjointSets sets(nv);
  for (const Triangle& t : tris) {
    sets.unite(t[0], t[1]);
    sets.unite(t[0], t[2]);
  }
  std::vector<std::uint32_t> label(nv, detail::kNone);
  struct Counts {
    std::int64_t v = 0, e = 0, f = 0, b = 0;
  };
  std::vector<Counts> comps;
  auto comp_of = [&](std::uint32_t v) -> Counts& {
    const std::uint32_t r = sets.find(v);
    if (label[r] == detail::kNone) {
      label[r] = static_cast<std::uint32_t>(comps.size());
      comps.emplace_back();
    }
    return comps[label[r]];
  };
  for (const Triangle& t : tris) ++comp_of(t[0]).f;
  for (std::uint32_t v = 0; v < nv; ++v)
    if (referenced[v]) ++comp_of(v).v;
  for (std::uint32_t v = 0; v < nv; ++v)
    if (edges_from[v] > 0) comp_of(v).e += edges_from[v];
  for (std::size_t l = 0; l < loops.count(); ++l) ++comp_of(loops.vertices[loops.first[l]]).b;

  report.components = comps.size();
  report.euler = static_cast<std::int64_t>(report.vertices) - static_cast<std::int64_t>(report.edges) +
                 static_cast<std::int64_t>(report.faces);
  report.is_manifold = report.nonmanifold_edges == 0 && report.nonmanifold_vertices == 0;
  report.is_closed = report.is_manifold && report.boundary_edges == 0;
  std::size_t largest = 0;
  for (std::size_t c = 0; c < comps.size(); ++c)
    if (comps[c].f > comps[largest].f) largest = c;
  if (!comps.empty()) report.largest_component_faces = static_cast<std::size_t>(comps[largest].f);
  if (!report.is_manifold && report.nonmanifold_edges == 0 && repeated_index_faces == 0) {
    // Pinched only at vertices: count on the mesh with every corner fan its
    // own vertex, which is manifold.
    Mesh split;
    std::vector<std::uint32_t> copy(fan.size(), detail::kNone);
    for (std::uint32_t c = 0; c < fan.size(); ++c) {
      const std::uint32_t root = fan[c];
      if (copy[root] == detail::kNone) {
        copy[root] = static_cast<std::uint32_t>(split.positions.size());
        split.positions.push_back(mesh.positions[tris[c / 3][c % 3]]);
      }
    }
    split.triangles.resize(tris.size());
    for (std::uint32_t c = 0; c < fan.size(); ++c) split.triangles[c / 3][c % 3] = copy[fan[c]];
    const TopologyReport s = topology_report(split);
    if (s.is_manifold) {
      report.genus = s.genus;
      report.largest_component_genus = s.largest_component_genus;
      report.split_vertices = s.vertices - report.vertices;
    }
    return report;
  }
  if (report.is_manifold) {
    auto genus_of = [](const Counts& c) { return (2 - (c.v - c.e + c.f) - c.b) / 2; };
    std::int64_t genus = 0;
    for (const Counts& c : comps) genus += genus_of(c);
    report.genus = genus;
    if (!comps.empty()) report.largest_component_genus = genus_of(comps[largest]);
  }
  return report;
}

std::vector<ReportField> report_fields(const TopologyReport& r) {
  const auto count = [](std::size_t n) { return static_cast<std::int64_t>(n); };
  const auto genus = [](const std::optional<std::int64_t>& g) -> std::variant<std::int64_t, bool, std::monostate> {
    if (g) return *g;
    return std::monostate{};
  };
  return {{"vertices", count(r.vertices)},
          {"isolated_vertices", count(r.isolated_vertices)},
          {"edges", count(r.edges)},
          {"faces", count(r.faces)},
          {"components", count(r.components)},
          {"boundary_loops", count(r.boundary_loops)},
          {"boundary_edges", count(r.boundary_edges)},
          {"nonmanifold_edges", count(r.nonmanifold_edges)},
          {"nonmanifold_vertices", count(r.nonmanifold_vertices)},
          {"degenerate_faces", count(r.degenerate_faces)},
          {"duplicate_faces", count(r.duplicate_faces)},
          {"euler", r.euler},
          {"manifold", r.is_manifold},
          {"closed", r.is_closed},
          {"genus", genus(r.genus)},
          {"largest_component_genus", genus(r.largest_component_genus)},
          {"largest_component_faces", count(r.largest_component_faces)},
          {"split_vertices", count(r.split_vertices)}};
}

}  // namespace holefill::mesh
