#pragma once
// A small, independent topology checker for the marching-cubes and shapes
// tests (deliberately not mesh::topology_report, so the two can check each
// other): directed-edge uniqueness (every edge in exactly two faces, with
// opposite orientations), a single cycle as every vertex link, components,
// Euler characteristic and genus.
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

#include "core/core.h"

namespace holefill::test {

struct ClosedManifoldCheck {
  bool is_closed_manifold = false;  // all of the below held
  std::string problem;              // the first violation found, if any
  std::size_t vertices = 0;         // referenced vertices
  std::size_t unreferenced_vertices = 0;
  std::size_t edges = 0;
  std::size_t faces = 0;
  std::size_t components = 0;
  std::int64_t euler = 0;
  std::int64_t genus = 0;    // sum over components of (2 - chi) / 2
  double signed_volume = 0;  // by the divergence theorem; > 0 when outward
};

inline ClosedManifoldCheck check_closed_manifold(const Mesh& mesh) {
  ClosedManifoldCheck r;
  const std::size_t n = mesh.positions.size();
  r.faces = mesh.triangles.size();
  const auto fail = [&r](std::string what) {
    if (r.problem.empty()) r.problem = std::move(what);
  };

  std::vector<std::uint64_t> half_edges;
  half_edges.reserve(3 * r.faces);
  std::vector<int> uses(n, 0);
  for (std::size_t f = 0; f < r.faces; ++f) {
    const auto& t = mesh.triangles[f];
    for (int c = 0; c < 3; ++c) {
      if (t[c] >= n) {
        fail("face " + std::to_string(f) + ": index out of range");
        return r;
      }
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) fail("face " + std::to_string(f) + ": repeated index");
    for (int c = 0; c < 3; ++c) {
      half_edges.push_back((std::uint64_t{t[c]} << 32) | t[(c + 1) % 3]);
      ++uses[t[c]];
    }
    const Vec3f a = mesh.positions[t[0]], b = mesh.positions[t[1]], c = mesh.positions[t[2]];
    r.signed_volume += static_cast<double>(dot(a, cross(b, c))) / 6.0;
  }
  std::sort(half_edges.begin(), half_edges.end());
  for (std::size_t i = 0; i < half_edges.size(); ++i) {
    const std::uint64_t h = half_edges[i];
    if (i + 1 < half_edges.size() && half_edges[i + 1] == h) {
      fail("directed edge " + std::to_string(h >> 32) + "->" + std::to_string(h & 0xffffffffu) +
           " in two faces (edge in more than two faces or inconsistent orientation)");
    }
    const std::uint64_t rev = (h << 32) | (h >> 32);
    if (!std::binary_search(half_edges.begin(), half_edges.end(), rev)) {
      fail("edge " + std::to_string(h >> 32) + "-" + std::to_string(h & 0xffffffffu) +
           " has no opposite face (boundary)");
    }
  }
  r.edges = half_edges.size() / 2;

  // Vertex links: for face (v, b, c) the link of v has the arc b -> c.
  std::vector<std::size_t> start(n + 1, 0);
  for (std::size_t v = 0; v < n; ++v) start[v + 1] = start[v] + uses[v];
  std::vector<std::array<std::uint32_t, 2>> arcs(start[n]);
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  for (const auto& t : mesh.triangles) {
    for (int c = 0; c < 3; ++c) arcs[fill[t[c]]++] = {t[(c + 1) % 3], t[(c + 2) % 3]};
  }
  for (std::size_t v = 0; v < n; ++v) {
    if (uses[v] == 0) {
      ++r.unreferenced_vertices;
      continue;
    }
    ++r.vertices;
    const auto begin = arcs.begin() + static_cast<std::ptrdiff_t>(start[v]);
    const auto end = arcs.begin() + static_cast<std::ptrdiff_t>(start[v + 1]);
    std::sort(begin, end);
    std::uint32_t cur = (*begin)[0];
    std::size_t steps = 0;
    do {
      const auto it = std::lower_bound(begin, end, std::array<std::uint32_t, 2>{cur, 0});
      if (it == end || (*it)[0] != cur) break;
      cur = (*it)[1];
      ++steps;
    } while (cur != (*begin)[0] && steps <= static_cast<std::size_t>(uses[v]));
    if (cur != (*begin)[0] || steps != static_cast<std::size_t>(uses[v])) {
      fail("vertex " + std::to_string(v) + ": link is not a single cycle");
    }
  }
  if (r.unreferenced_vertices > 0) fail(std::to_string(r.unreferenced_vertices) + " unreferenced vertices");

  std::vector<std::uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  const auto find = [&parent](std::uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const auto& t : mesh.triangles) {
    parent[find(t[1])] = find(t[0]);
    parent[find(t[2])] = find(t[0]);
  }
  for (std::size_t v = 0; v < n; ++v) {
    if (uses[v] > 0 && find(static_cast<std::uint32_t>(v)) == v) ++r.components;
  }
  r.euler =
      static_cast<std::int64_t>(r.vertices) - static_cast<std::int64_t>(r.edges) + static_cast<std::int64_t>(r.faces);
  r.genus = (2 * static_cast<std::int64_t>(r.components) - r.euler) / 2;
  r.is_closed_manifold = r.problem.empty();
  return r;
}

}  // namespace holefill::test
