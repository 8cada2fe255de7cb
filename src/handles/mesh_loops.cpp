// Short non-separating loops on the marching-cubes mesh of the grid, and
// the digital cross-sections they span (detail/mesh_loops.h).
#include "handles/detail/mesh_loops.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <queue>
#include <span>
#include <unordered_set>
#include <utility>

#include "mesh/mesh.h"

namespace holefill::handles::detail {
namespace {

// The grid's inside as a field for marching cubes: -1 inside, +1 outside,
// so every vertex is the midpoint of its grid edge.
class GridSampler final : public mesh::ScalarSampler {
 public:
  explicit GridSampler(const SolidGrid& grid) : grid_(grid) {}
  Dims dims() const override { return {grid_.nx(), grid_.ny(), grid_.nz()}; }
  void sample_row(int y, int z, std::span<float> out) const override {
    const SolidGrid::Row row = grid_.row(y, z);
    for (int x = 0; x < grid_.nx(); ++x) out[x] = (row[x] & kInside) ? -1.0f : 1.0f;
  }

 private:
  const SolidGrid& grid_;
};

// The mesh with what the search needs: each vertex's neighbours in cyclic
// order round it (its link) and its faces, and the two voxels of its edge.
struct LoopMesh {
  std::vector<Vec3f> positions;  // grid voxel units
  std::vector<std::array<std::uint32_t, 3>> faces;
  std::vector<std::uint32_t> first;     // per vertex, into ring and incident
  std::vector<std::uint32_t> ring;      // link in cyclic order
  std::vector<std::uint32_t> incident;  // faces round the vertex
  std::vector<std::size_t> inside_voxel, outside_voxel;

  std::span<const std::uint32_t> link(std::uint32_t v) const {
    return {ring.data() + first[v], ring.data() + first[v + 1]};
  }
  std::span<const std::uint32_t> faces_of(std::uint32_t v) const {
    return {incident.data() + first[v], incident.data() + first[v + 1]};
  }
  float length(std::uint32_t a, std::uint32_t b) const { return norm(positions[a] - positions[b]); }
  // The face other than f with edge (a, b), or f itself where there is none.
  std::uint32_t across(std::uint32_t f, std::uint32_t a, std::uint32_t b) const {
    for (std::uint32_t g : faces_of(a)) {
      const auto& t = faces[g];
      if (g != f && (t[0] == b || t[1] == b || t[2] == b)) return g;
    }
    return f;
  }
};

LoopMesh loop_mesh(const SolidGrid& grid) {
  mesh::MarchingCubesOptions mc;
  mc.iso = 0.0f;
  mc.origin = {0, 0, 0};
  mc.voxel_size = 1.0f;
  Mesh m = mesh::marching_cubes(GridSampler(grid), mc);
  LoopMesh out;
  out.positions = std::move(m.positions);
  out.faces = std::move(m.triangles);
  const std::size_t nv = out.positions.size();
  mesh::VertexCorners around = mesh::vertex_corners(out.faces, nv);
  // Per vertex, the directed link edge of each face round it (b -> c for
  // face (v, b, c)); chained, they give the link in order. The mesh is a
  // closed 2-manifold (mesh.h), so the chain is one cycle through all.
  std::vector<std::array<std::uint32_t, 2>> link_edges(around.corners.size());
  out.incident.resize(around.corners.size());
  for (std::size_t at = 0; at < around.corners.size(); ++at) {
    const std::uint32_t c = around.corners[at], f = c / 3, k = c % 3;
    const auto& t = out.faces[f];
    link_edges[at] = {t[(k + 1) % 3], t[(k + 2) % 3]};
    out.incident[at] = f;
  }
  out.first = std::move(around.first);
  out.ring.resize(out.first[nv]);
  for (std::size_t v = 0; v < nv; ++v) {
    const std::uint32_t b = out.first[v], e = out.first[v + 1];
    std::uint32_t cur = link_edges[b][0];
    for (std::uint32_t k = b; k < e; ++k) {
      out.ring[k] = cur;
      for (std::uint32_t j = b; j < e; ++j)
        if (link_edges[j][0] == cur) {
          cur = link_edges[j][1];
          break;
        }
    }
  }
  out.inside_voxel.resize(nv);
  out.outside_voxel.resize(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    const Vec3f p = out.positions[v];
    std::array<int, 3> lo{}, hi{};
    for (int a = 0; a < 3; ++a) {
      lo[a] = static_cast<int>(std::floor(p[a]));
      hi[a] = p[a] - static_cast<float>(lo[a]) > 0.25f ? lo[a] + 1 : lo[a];
    }
    const std::size_t i = grid.index(lo[0], lo[1], lo[2]), j = grid.index(hi[0], hi[1], hi[2]);
    out.inside_voxel[v] = grid.is_inside(i) ? i : j;
    out.outside_voxel[v] = grid.is_inside(i) ? j : i;
  }
  return out;
}

// Cube masks of the 6- and 18-neighbours.
constexpr Cube kNeighbours6 =
    (Cube{1} << 4) | (Cube{1} << 10) | (Cube{1} << 12) | (Cube{1} << 14) | (Cube{1} << 16) | (Cube{1} << 22);
constexpr Cube kNeighbours18 =
    ((Cube{1} << 27) - 1) & ~((Cube{1} << 0) | (Cube{1} << 2) | (Cube{1} << 6) | (Cube{1} << 8) | (Cube{1} << 18) |
                              (Cube{1} << 20) | (Cube{1} << 24) | (Cube{1} << 26) | (Cube{1} << 13));

// Seeds cover the mesh: after each ball, the vertices within this fraction
// of its radius seed no other. A loop round a tube of girth g is closed
// from a seed d away when g / 2 + d is within the radius, but the loops
// from seeds off the tightest loop are skewed and their planes cut worse:
// a half reaches the same genus on the bunny and the dragon in two thirds
// of the time (docs/evidence/handle-methods.md), but misses the plug of a
// small torus under a generous threshold (MeshLoops.RemovesTheHandleOfATorusInEachPlane).
constexpr float kCoverFraction = 1.0f / 3;
// Candidate loops tested per ball beyond those its Euler characteristic
// asks for: the shortest are usually the bumps and pinholes of the front.
constexpr std::size_t kExtraTests = 4;
// Faces the side search may visit before it gives up and keeps the loop
// (try_apply then decides).
constexpr std::size_t kSideBudget = 400'000;

class LoopFinder {
 public:
  LoopFinder(const LoopMesh& m, float max_loop) : m_(m), max_loop_(max_loop), radius_(max_loop / 2) {
    const std::size_t nv = m.positions.size();
    dist_.assign(nv, 0);
    parent_.assign(nv, 0);
    seen_.assign(nv, 0);
    settled_.assign(nv, 0);
    mark_.assign(nv, 0);
    loop_pos_.assign(nv, 0);
    face_mark_.assign(m.faces.size(), 0);
  }

  // The non-separating loops found from `seed` (vertex lists in order);
  // marks the vertices near the seed in `covered`.
  std::vector<std::vector<std::uint32_t>> grow(std::uint32_t seed, std::vector<std::uint8_t>& covered,
                                               MeshLoopStats& stats) {
    ++stamp_;
    struct Event {
      float length;
      std::uint32_t v, a, b;
    };
    std::vector<Event> events;
    std::vector<std::uint32_t> settled_order;
    using Item = std::pair<float, std::uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
    dist_[seed] = 0;
    parent_[seed] = seed;
    seen_[seed] = stamp_;
    heap.emplace(0.0f, seed);
    std::int64_t chi = 0;  // of the ball: settled vertices, their edges and faces
    bool whole = true;     // the ball is its whole piece (a closed surface)
    while (!heap.empty()) {
      const auto [d, v] = heap.top();
      heap.pop();
      if (settled_[v] == stamp_ || d > dist_[v]) continue;
      if (d > radius_) {
        whole = false;
        break;
      }
      settled_[v] = stamp_;
      settled_order.push_back(v);
      const auto link = m_.link(v);
      const std::size_t n = link.size();
      // Arcs of settled neighbours round v: v adds 1 vertex, |S| edges and
      // |S| - arcs faces, unless its whole link is settled (a hole closes).
      std::size_t settled_count = 0, arcs = 0;
      for (std::size_t k = 0; k < n; ++k) {
        const bool in = settled_[link[k]] == stamp_;
        settled_count += in;
        if (in && settled_[link[(k + n - 1) % n]] != stamp_) ++arcs;
      }
      if (settled_count == n || settled_count == 0) {
        chi += 1;
      } else {
        chi += 1 - static_cast<std::int64_t>(arcs);
        if (arcs >= 2) {
          // The front meets itself at v: the nearest settled vertex of each
          // arc; the arc of v's parent closes a loop with each other one.
          std::vector<std::uint32_t> nearest;
          for (std::size_t k = 0; k < n; ++k) {
            if (settled_[link[k]] != stamp_ || settled_[link[(k + n - 1) % n]] == stamp_) continue;
            std::uint32_t best = link[k];
            for (std::size_t j = k; settled_[link[j % n]] == stamp_ && j < k + n; ++j)
              if (dist_[link[j % n]] < dist_[best]) best = link[j % n];
            nearest.push_back(best);
          }
          std::size_t home = 0;
          for (std::size_t k = 0; k < nearest.size(); ++k)
            if (dist_[nearest[k]] < dist_[nearest[home]]) home = k;
          for (std::size_t k = 0; k < nearest.size(); ++k) {
            if (k == home) continue;
            const std::uint32_t a = nearest[home], b = nearest[k];
            const float length =
                dist_[a] + m_.length(v, a) + dist_[b] + m_.length(v, b) - 2 * dist_[common_ancestor(a, b)];
            if (length <= max_loop_) events.push_back({length, v, a, b});
          }
        }
      }
      for (std::uint32_t u : link) {
        if (settled_[u] == stamp_) continue;
        const float nd = d + m_.length(v, u);
        if (seen_[u] != stamp_ || nd < dist_[u]) {
          seen_[u] = stamp_;
          dist_[u] = nd;
          parent_[u] = v;
          heap.emplace(nd, u);
        }
      }
    }
    for (std::uint32_t v : settled_order)
      if (dist_[v] <= kCoverFraction * radius_) covered[v] = 1;
    std::vector<std::vector<std::uint32_t>> loops;
    // A ball that ends a disk (or a sphere) holds no loop that fails to
    // bound a disk. Otherwise its first homology has rank 1 - chi (2 - chi
    // closed): that many loops are wanted, but the shortest events are
    // often one handle's loop seen twice, so a few more are tested and
    // every non-separating one kept (the sites drop duplicates).
    const std::int64_t rank = (whole ? 2 : 1) - chi;
    if (rank <= 0) return loops;
    std::sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.length < b.length; });
    const std::size_t wanted = static_cast<std::size_t>(rank);
    for (std::size_t e = 0; e < events.size() && e < wanted + kExtraTests; ++e) {
      std::vector<std::uint32_t> loop = loop_of(events[e].v, events[e].a, events[e].b);
      if (non_separating(loop)) {
        loops.push_back(std::move(loop));
        ++stats.loops;
      } else {
        ++stats.separating_loops;
      }
    }
    return loops;
  }

 private:
  std::uint32_t common_ancestor(std::uint32_t a, std::uint32_t b) {
    ++mark_stamp_;
    for (std::uint32_t x = a;; x = parent_[x]) {
      mark_[x] = mark_stamp_;
      if (parent_[x] == x) break;
    }
    std::uint32_t x = b;
    while (mark_[x] != mark_stamp_) x = parent_[x];
    return x;
  }

  // v, then a up to the common ancestor, then down to b.
  std::vector<std::uint32_t> loop_of(std::uint32_t v, std::uint32_t a, std::uint32_t b) {
    const std::uint32_t top = common_ancestor(a, b);
    std::vector<std::uint32_t> loop{v};
    for (std::uint32_t x = a; x != top; x = parent_[x]) loop.push_back(x);
    loop.push_back(top);
    std::vector<std::uint32_t> down;
    for (std::uint32_t x = b; x != top; x = parent_[x]) down.push_back(x);
    loop.insert(loop.end(), down.rbegin(), down.rend());
    return loop;
  }

  // Whether the mesh cut along the loop stays connected: faces are searched
  // from both sides of its first edge at once, never across a loop edge;
  // a side that runs out first is enclosed by the loop. Past the budget the
  // loop is kept.
  bool non_separating(const std::vector<std::uint32_t>& loop) {
    if (loop.size() < 3) return false;
    ++loop_stamp_;
    const std::size_t n = loop.size();
    for (std::size_t k = 0; k < n; ++k) loop_pos_[loop[k]] = static_cast<std::uint32_t>(k);
    // loop_pos_ is valid where in_loop_ holds the vertex
    in_loop_.clear();
    in_loop_.insert(loop.begin(), loop.end());
    auto loop_edge = [&](std::uint32_t a, std::uint32_t b) {
      if (!in_loop_.count(a) || !in_loop_.count(b)) return false;
      const std::size_t d = loop_pos_[a] > loop_pos_[b] ? loop_pos_[a] - loop_pos_[b] : loop_pos_[b] - loop_pos_[a];
      return d == 1 || d == n - 1;
    };
    std::array<std::uint32_t, 2> start{};
    int found = 0;
    for (std::uint32_t f : m_.faces_of(loop[0])) {
      const auto& t = m_.faces[f];
      if ((t[0] == loop[1] || t[1] == loop[1] || t[2] == loop[1]) && found < 2) start[found++] = f;
    }
    if (found < 2) return false;
    const std::uint32_t side_a = 2 * loop_stamp_, side_b = 2 * loop_stamp_ + 1;
    std::array<std::vector<std::uint32_t>, 2> queue{std::vector<std::uint32_t>{start[0]},
                                                    std::vector<std::uint32_t>{start[1]}};
    face_mark_[start[0]] = side_a;
    face_mark_[start[1]] = side_b;
    std::array<std::size_t, 2> head{0, 0};
    for (std::size_t visited = 0;; ++visited) {
      if (visited > kSideBudget) return true;
      for (int s = 0; s < 2; ++s) {
        if (head[s] == queue[s].size()) return false;
        const std::uint32_t f = queue[s][head[s]++];
        const auto& t = m_.faces[f];
        for (int k = 0; k < 3; ++k) {
          const std::uint32_t a = t[k], b = t[(k + 1) % 3];
          if (loop_edge(a, b)) continue;
          const std::uint32_t g = m_.across(f, a, b);
          if (face_mark_[g] == (s ? side_b : side_a)) continue;
          if (face_mark_[g] == (s ? side_a : side_b)) return true;
          face_mark_[g] = s ? side_b : side_a;
          queue[s].push_back(g);
        }
      }
    }
  }

  const LoopMesh& m_;
  float max_loop_, radius_;
  std::vector<float> dist_;
  std::vector<std::uint32_t> parent_, seen_, settled_, mark_, loop_pos_, face_mark_;
  std::unordered_set<std::uint32_t> in_loop_;
  std::uint32_t stamp_ = 0, mark_stamp_ = 0, loop_stamp_ = 0;
};

// The voxels on one side of the surface of a digital plane through the
// loop: the plane of its Newell normal through its centroid, thick enough
// that no 6-path of the inside (cut: max |n_i|) or 18-path of the outside
// (fill: |n|_1) crosses it, within a voxel of the loop's farthest vertex,
// connected to the loop's own voxels on that side (see below), all
// flippable. Empty for a loop that spans no plane.
std::vector<std::size_t> cross_section(const SolidGrid& grid, const LoopMesh& m, const std::vector<std::uint32_t>& loop,
                                       Repair repair) {
  Vec3f c{};
  for (std::uint32_t v : loop) c += m.positions[v];
  c = c / static_cast<float>(loop.size());
  Vec3f n{};
  float reach = 0;
  for (std::size_t k = 0; k < loop.size(); ++k) {
    const Vec3f p = m.positions[loop[k]] - c, q = m.positions[loop[(k + 1) % loop.size()]] - c;
    n += cross(p, q);
    reach = std::max(reach, norm(p));
  }
  const float len = norm(n);
  if (!(len > 1e-3f)) return {};
  n = n / len;
  const bool want_inside = repair == Repair::kCut;
  const float half = 0.5f * (want_inside ? std::max({std::abs(n.x), std::abs(n.y), std::abs(n.z)})
                                         : std::abs(n.x) + std::abs(n.y) + std::abs(n.z));
  reach += 1.0f;
  auto accept = [&](std::size_t i) {
    if (grid.is_inside(i) != want_inside || !(grid[i] & kFlippable) || grid.on_border(i)) return false;
    const auto xyz = grid.coords(i);
    const Vec3f p = Vec3f{static_cast<float>(xyz[0]), static_cast<float>(xyz[1]), static_cast<float>(xyz[2])} - c;
    // Half-open, as an arithmetic plane: a plane through voxel centres
    // takes one layer, not two (describe() would measure a two-layer rim's
    // loop twice as long).
    const float d = dot(n, p);
    return d > -half && d <= half && norm(p) <= reach;
  };
  std::unordered_set<std::size_t> in;
  std::vector<std::size_t> voxels;
  for (std::uint32_t v : loop) {
    const std::size_t i = want_inside ? m.inside_voxel[v] : m.outside_voxel[v];
    if (!in.count(i) && accept(i)) {
      in.insert(i);
      voxels.push_back(i);
    }
  }
  // Grown in the connectivity of the side the site joins (6 for a fill,
  // which becomes inside; 18 for a cut, which becomes outside), from voxels
  // next to that side: a voxel joined only by a corner would become a piece
  // or a cavity of its own, which try_apply counts as a handle removed.
  const auto& off = grid.neighbour_offsets();
  const Cube adjacency = want_inside ? kNeighbours18 : kNeighbours6;
  for (std::size_t head = 0; head < voxels.size(); ++head)
    for (int b = 0; b < 27; ++b) {
      const std::size_t j = voxels[head] + off[b];
      if (!(adjacency & (Cube{1} << b)) || in.count(j) || !accept(j)) continue;
      in.insert(j);
      voxels.push_back(j);
    }
  return voxels;
}

// The loop's own voxels on one side, flippable ones only: the ring. Across
// a handle one or two voxels thick it is the whole cross-section, and
// smaller than the plane's, which often takes a second layer where the loop
// is bent.
std::vector<std::size_t> loop_voxels(const SolidGrid& grid, const LoopMesh& m, const std::vector<std::uint32_t>& loop,
                                     Repair repair) {
  std::vector<std::size_t> voxels;
  for (std::uint32_t v : loop) {
    const std::size_t i = repair == Repair::kCut ? m.inside_voxel[v] : m.outside_voxel[v];
    if ((grid[i] & kFlippable) && !grid.on_border(i)) voxels.push_back(i);
  }
  std::sort(voxels.begin(), voxels.end());
  voxels.erase(std::unique(voxels.begin(), voxels.end()), voxels.end());
  return voxels;
}

}  // namespace

MeshLoopResult mesh_loop_sites(const SolidGrid& grid, bool fills, bool cuts, double max_loop_voxels) {
  MeshLoopResult result;
  MeshLoopStats& stats = result.stats;
  std::vector<MeshLoopSite>& sites = result.sites;
  if (!fills && !cuts) return result;
  const LoopMesh m = loop_mesh(grid);
  const std::size_t nv = m.positions.size();
  stats.mesh_vertices = static_cast<std::int64_t>(nv);
  LoopFinder finder(m, static_cast<float>(max_loop_voxels));
  // Seeds only where a repair could start: a vertex with a flippable voxel.
  std::vector<std::uint8_t> covered(nv, 0);
  std::vector<std::pair<float, std::vector<std::uint32_t>>> loops;
  for (std::uint32_t s = 0; s < nv; ++s) {
    if (covered[s] || !((grid[m.inside_voxel[s]] | grid[m.outside_voxel[s]]) & kFlippable)) continue;
    ++stats.seeds;
    for (std::vector<std::uint32_t>& loop : finder.grow(s, covered, stats)) {
      float length = 0;
      for (std::size_t k = 0; k < loop.size(); ++k) length += m.length(loop[k], loop[(k + 1) % loop.size()]);
      loops.emplace_back(length, std::move(loop));
    }
  }
  // Shortest first, so that of the loops round one handle (seen from
  // several seeds) the tightest gives its sites and the others, sharing
  // half their voxels or more with earlier sites, are dropped. (Any overlap
  // is too strict: the collar that a tube's loop offers as a fill crosses
  // the plug of the hole beside it.)
  std::stable_sort(loops.begin(), loops.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  // Voxels of the sites so far, per repair and kind (the plane, the ring).
  std::array<std::unordered_set<std::size_t>, 4> used;
  for (const auto& [length, loop] : loops)
    for (Repair repair : {Repair::kFill, Repair::kCut}) {
      if (repair == Repair::kFill ? !fills : !cuts) continue;
      for (int ring = 0; ring < 2; ++ring) {
        std::vector<std::size_t> voxels =
            ring ? loop_voxels(grid, m, loop, repair) : cross_section(grid, m, loop, repair);
        auto& seen = used[2 * (repair == Repair::kCut) + ring];
        const auto shared = std::count_if(voxels.begin(), voxels.end(), [&](std::size_t i) { return seen.count(i); });
        if (voxels.empty() || 2 * static_cast<std::size_t>(shared) >= voxels.size()) continue;
        seen.insert(voxels.begin(), voxels.end());
        sites.push_back({repair, std::move(voxels)});
      }
    }
  return result;
}

double mesh_loop_max_voxels(const HandleRemovalOptions& opts, double voxel_size_m) {
  if (opts.genus_target) return 2 * std::numbers::pi * 16 * 1.3;
  return 1.3 * opts.max_loop_m / voxel_size_m;
}

}  // namespace holefill::handles::detail
