#pragma once
// Internal to holefill::mesh: the combinatorial structures shared by the
// topology report and the triangle-fan filler (edge table, corner fans,
// boundary loops). Never included from outside src/mesh.
#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "core/core.h"

namespace holefill::mesh::detail {

using Triangle = std::array<std::uint32_t, 3>;
inline constexpr std::uint32_t kNone = 0xffffffffu;

// Throws InputError "<where>: face F, corner K: vertex index I >= vertex
// count N" for the first out-of-range index, and when the counts do not fit
// the 32-bit ids used here.
void validate_indices(std::span<const Triangle> tris, std::size_t vertex_count, std::string_view where);

// True when two indices of the face are equal.
inline bool has_repeated_index(const Triangle& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; }

// True when the face has zero area: the cross product of two of its edges
// is exactly zero, computed in double so that only truly collinear corners
// count (what TopologyReport::degenerate_faces counts besides repeated
// indices).
inline bool has_zero_area(const Vec3f& p0, const Vec3f& p1, const Vec3f& p2) {
  const double ax = double{p1.x} - p0.x, ay = double{p1.y} - p0.y, az = double{p1.z} - p0.z;
  const double bx = double{p2.x} - p0.x, by = double{p2.y} - p0.y, bz = double{p2.z} - p0.z;
  return ay * bz - az * by == 0 && az * bx - ax * bz == 0 && ax * by - ay * bx == 0;
}

// Occurrence o = 3 * face + k stands for the face's directed edge
// tris[face][k] -> tris[face][(k + 1) % 3]. Self-loop edges (a face with a
// repeated index) have no occurrence.
struct EdgeTable {
  std::vector<std::uint32_t> lo, hi;  // endpoints of edge e, lo < hi; sorted by (lo, hi)
  std::vector<std::uint32_t> first;   // occurrences of e are occ[first[e] .. first[e + 1])
  std::vector<std::uint32_t> occ;     // grouped by edge, increasing within an edge

  std::size_t edge_count() const { return lo.size(); }
  std::uint32_t occurrences(std::size_t e) const { return first[e + 1] - first[e]; }
};

// The occurrences bucketed by their edge's lower endpoint v and sorted in
// each bucket: keys[start[v] .. start[v + 1]) hold (higher endpoint << 32
// | occurrence), so an edge is a run of equal higher endpoints; the edges
// of lower endpoints before v number edge_first[v]. 8 bytes an occurrence,
// against 4 and 12 an edge more for the EdgeTable made from it.
struct EdgeKeys {
  std::vector<std::uint32_t> start;       // vertex count + 1
  std::vector<std::uint64_t> keys;        // one per occurrence
  std::vector<std::uint32_t> edge_first;  // vertex count + 1

  std::size_t edge_count() const { return edge_first.back(); }
  static std::uint32_t higher(std::uint64_t key) { return static_cast<std::uint32_t>(key >> 32); }
  static std::uint32_t occurrence(std::uint64_t key) { return static_cast<std::uint32_t>(key); }
  // f(v, higher endpoint, first key, end key) for each edge of lower
  // endpoint v in [v0, v1), in order.
  template <class F>
  void for_each_edge(std::size_t v0, std::size_t v1, F f) const {
    for (std::size_t v = v0; v < v1; ++v)
      for (std::uint32_t i = start[v]; i < start[v + 1];) {
        std::uint32_t j = i + 1;
        while (j < start[v + 1] && higher(keys[j]) == higher(keys[i])) ++j;
        f(static_cast<std::uint32_t>(v), higher(keys[i]), i, j);
        i = j;
      }
  }
};

// O(F) bucket by lower endpoint, then a sort inside each (small) bucket.
EdgeKeys sort_edge_keys(std::span<const Triangle> tris, std::size_t vertex_count);
EdgeTable build_edge_table(EdgeKeys sorted);
EdgeTable build_edge_table(std::span<const Triangle> tris, std::size_t vertex_count);

// Corner c = 3 * face + k is the face's corner at vertex tris[face][k].
// Returns for each corner the representative corner of its fan: the corners
// at one vertex joined across edges in exactly two faces. A vertex whose
// corners form one fan has a single representative.
std::vector<std::uint32_t> corner_fans(std::span<const Triangle> tris, const EdgeTable& edges);

// The corner of occurrence `o` at its endpoint `vertex`.
inline std::uint32_t corner_at(std::span<const Triangle> tris, std::uint32_t o, std::uint32_t vertex) {
  const std::uint32_t f = o / 3, k = o % 3;
  return tris[f][k] == vertex ? o : 3 * f + (k + 1) % 3;
}

// Boundary chains: edges in exactly one face. At each vertex the two ends
// of a fan are paired (the fan's rotation takes the boundary in on one side
// and out on the other); leftover ends (non-manifold configurations) are
// paired in a fixed order, and an end left over after that ends an open
// chain. Every closed walk is split where it passes a vertex a second time,
// so each closed loop visits its vertices once.
struct BoundaryLoops {
  std::vector<std::uint32_t> vertices;  // start vertex of each step, loop by loop
  std::vector<std::uint32_t> edges;     // edge (EdgeTable id) of each step, from that vertex
  std::vector<std::uint32_t> first;     // loop l spans [first[l], first[l + 1])
  std::vector<std::uint8_t> is_closed;  // per loop; open chains end at a dangling end

  std::size_t count() const { return is_closed.size(); }
};

BoundaryLoops trace_boundary_loops(std::span<const Triangle> tris, const EdgeTable& edges,
                                   std::span<const std::uint32_t> fan_root, std::size_t vertex_count);

}  // namespace holefill::mesh::detail
