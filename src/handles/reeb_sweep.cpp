// The Reeb-graph sweep: slice components by runs, the graphs of the inside
// and the outside, and the smallest cross-section on each of their cycles.
#include "handles/detail/reeb_sweep.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <unordered_map>
#include <utility>

namespace holefill::handles::detail {
namespace {

// A slice of the grid perpendicular to `axis`, as nu x nv bytes of flags
// (pixel (u, v) at u + nu v), with (u, v) the two other axes in order.
class SliceReader {
 public:
  SliceReader(const SolidGrid& grid, int axis) : grid_(grid), axis_(axis) {
    const std::array<int, 3> n{grid.nx(), grid.ny(), grid.nz()};
    nw_ = n[axis];
    nu_ = axis == 0 ? n[1] : n[0];
    nv_ = axis == 2 ? n[1] : n[2];
    if (axis != 0) buffer_.resize(std::size_t(nu_) * nv_);
  }
  int nu() const { return nu_; }
  int nv() const { return nv_; }
  int nw() const { return nw_; }
  std::size_t grid_index(int u, int v, int w) const {
    switch (axis_) {
      case 0: return grid_.index(w, u, v);
      case 1: return grid_.index(u, w, v);
      default: return grid_.index(u, v, w);
    }
  }
  // Valid until the next call; slices must be read in increasing w.
  const std::uint8_t* slice(int w) {
    const std::size_t area = std::size_t(nu_) * nv_;
    if (axis_ != 0) {
      for (int v = 0; v < nv_; ++v)
        axis_ == 1 ? grid_.read_row(w, v, buffer_.data() + std::size_t(nu_) * v)
                   : grid_.read_row(v, w, buffer_.data() + std::size_t(nu_) * v);
      return buffer_.data();
    }
    // Along x a slice is a column of every row: read kBlock slices at once
    // so that each row's bytes are loaded once, not once per slice.
    if (block_w0_ < 0 || w >= block_w0_ + kBlock) {
      block_w0_ = w;
      const int count = std::min(kBlock, nw_ - w);
      buffer_.resize(area * kBlock);
      for (int v = 0; v < nv_; ++v)
        for (int u = 0; u < nu_; ++u) {
          const SolidGrid::Row row = grid_.row(u, v);
          const std::size_t at = std::size_t(u) + std::size_t(nu_) * v;
          for (int b = 0; b < count; ++b) buffer_[area * b + at] = row[w + b];
        }
    }
    return buffer_.data() + area * static_cast<std::size_t>(w - block_w0_);
  }

 private:
  static constexpr int kBlock = 32;
  const SolidGrid& grid_;
  int axis_;
  int nu_ = 0, nv_ = 0, nw_ = 0;
  std::vector<std::uint8_t> buffer_;
  int block_w0_ = -1;
};

struct Run {
  int u0, u1;          // inclusive
  std::uint32_t node;  // after labelling: the graph node (slice component)
};

struct Pixel {
  int u, v;
  std::uint32_t node;
};

// One side's runs in one slice, row by row.
struct SliceRuns {
  std::vector<Run> runs;
  std::vector<std::uint32_t> row_first;  // nv + 1
  std::vector<Pixel> small;              // the pixels of nodes that were eligible when labelled
};

// One of the two graphs of a sweep.
struct Graph {
  bool inside = true;                   // the side whose components are nodes
  std::vector<std::int64_t> voxels;     // per node
  std::vector<std::uint8_t> eligible;   // per node: a site it could be
  std::vector<std::uint64_t> edges;     // a << 32 | b, a < b
  std::vector<std::uint64_t> parallel;  // further edges between two nodes already joined, kept apart
  std::unordered_map<std::uint32_t, std::vector<std::size_t>> sites;  // voxels of eligible nodes
  SliceRuns previous, current;
};

// Splits every row of a slice into alternating inside and outside runs.
void split_slice(const std::uint8_t* px, int nu, int nv, SliceRuns& in, SliceRuns& out) {
  for (SliceRuns* s : {&in, &out}) {
    s->runs.clear();
    s->small.clear();
    s->row_first.assign(static_cast<std::size_t>(nv) + 1, 0);
  }
  for (int v = 0; v < nv; ++v) {
    in.row_first[v] = static_cast<std::uint32_t>(in.runs.size());
    out.row_first[v] = static_cast<std::uint32_t>(out.runs.size());
    const std::uint8_t* row = px + std::size_t(nu) * v;
    int u = 0;
    while (u < nu) {
      const bool inside = row[u] & kInside;
      const int start = u;
      // Runs are long: 8 voxels at a time while their inside bits agree.
      const std::uint64_t all = inside ? kInsideBits : 0;
      while (u + 8 <= nu) {
        std::uint64_t word;
        std::memcpy(&word, row + u, 8);
        if ((word & kInsideBits) != all) break;
        u += 8;
      }
      while (u < nu && bool(row[u] & kInside) == inside) ++u;
      (inside ? in : out).runs.push_back({start, u - 1, 0});
    }
  }
  in.row_first[nv] = static_cast<std::uint32_t>(in.runs.size());
  out.row_first[nv] = static_cast<std::uint32_t>(out.runs.size());
}

// Calls f(a, b) for each run a of `rows` overlapping run b of `other`,
// where runs `reach` apart in u still touch.
template <typename F>
void for_touching(const Run* a, const Run* a_end, const Run* b, const Run* b_end, int reach, F&& f) {
  for (; a != a_end; ++a) {
    while (b != b_end && b->u1 + reach < a->u0) ++b;
    for (const Run* c = b; c != b_end && c->u0 <= a->u1 + reach; ++c) f(*a, *c);
  }
}

// The node of pixel (u, v) of `s`, or UINT32_MAX where it is on the other side.
std::uint32_t node_at(const SliceRuns& s, int u, int v) {
  const Run* first = s.runs.data() + s.row_first[v];
  const Run* last = s.runs.data() + s.row_first[v + 1];
  const Run* r = std::upper_bound(first, last, u, [](int x, const Run& run) { return x < run.u0; });
  if (r == first) return UINT32_MAX;
  --r;
  return u <= r->u1 ? r->node : UINT32_MAX;
}

// A node and one of the neighbouring slice can touch in several places that
// no chain of adjacent links joins: each further contact closes a loop
// through these two nodes alone, which the one edge between them cannot
// show (Wood et al.'s handles within one ribbon between two slices). Only
// pairs with an eligible node matter (a loop through two large or
// forbidden nodes yields no site), so this is done from the eligible nodes'
// `pixels` in one slice against the runs of the other; with
// `skip_eligible_other`, pairs whose other node is eligible are left to the
// call from that node's side. Two links join when their ends in both slices
// are equal or adjacent (4-adjacent inside, 8-adjacent outside). Too many
// contacts give sites that try_apply refuses; too few, missed handles.
void add_parallel_contacts(Graph& g, std::vector<Pixel> pixels, const SliceRuns& other, int nu, int nv,
                           bool skip_eligible_other) {
  std::stable_sort(pixels.begin(), pixels.end(), [](const Pixel& a, const Pixel& b) { return a.node < b.node; });
  // Link offsets from a pixel to the other slice (index k), as in the edges.
  static constexpr std::array<std::array<int, 2>, 5> kPlus{{{0, 0}, {1, 0}, {-1, 0}, {0, 1}, {0, -1}}};
  const int link_count = g.inside ? 1 : 5;
  auto adjacent = [&](int du, int dv) {
    return g.inside ? std::abs(du) + std::abs(dv) <= 1 : std::max(std::abs(du), std::abs(dv)) <= 1;
  };
  struct Link {
    int u, v, k;
    std::uint32_t other;
  };
  std::vector<Link> links;
  std::unordered_map<std::uint64_t, std::uint32_t> at;
  for (std::size_t begin = 0; begin < pixels.size();) {
    std::size_t end = begin;
    while (end < pixels.size() && pixels[end].node == pixels[begin].node) ++end;
    const std::uint32_t node = pixels[begin].node;
    if (!g.eligible[node]) {
      begin = end;
      continue;
    }
    links.clear();
    at.clear();
    for (std::size_t p = begin; p < end; ++p)
      for (int k = 0; k < link_count; ++k) {
        const int u = pixels[p].u + kPlus[k][0], v = pixels[p].v + kPlus[k][1];
        if (u < 0 || v < 0 || u >= nu || v >= nv) continue;
        const std::uint32_t z = node_at(other, u, v);
        if (z == UINT32_MAX || (skip_eligible_other && g.eligible[z])) continue;
        at.emplace((std::uint64_t(pixels[p].u) + std::uint64_t(nu) * pixels[p].v) * 5 + k,
                   static_cast<std::uint32_t>(links.size()));
        links.push_back({pixels[p].u, pixels[p].v, k, z});
      }
    DisjointSets sets(links.size());
    for (std::uint32_t l = 0; l < links.size(); ++l) {
      const Link& a = links[l];
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          if (!adjacent(du, dv)) continue;
          const int u = a.u + du, v = a.v + dv;
          if (u < 0 || v < 0 || u >= nu || v >= nv) continue;
          for (int k = 0; k < link_count; ++k) {
            const auto it = at.find((std::uint64_t(u) + std::uint64_t(nu) * v) * 5 + k);
            if (it == at.end()) continue;
            if (adjacent(du + kPlus[k][0] - kPlus[a.k][0], dv + kPlus[k][1] - kPlus[a.k][1])) sets.unite(l, it->second);
          }
        }
    }
    // Contacts per other node: each one past the first is a parallel edge.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> contacts;  // (other node, root)
    for (std::uint32_t l = 0; l < links.size(); ++l) contacts.emplace_back(links[l].other, sets.find(l));
    std::sort(contacts.begin(), contacts.end());
    contacts.erase(std::unique(contacts.begin(), contacts.end()), contacts.end());
    for (std::size_t c = 1; c < contacts.size(); ++c)
      if (contacts[c].first == contacts[c - 1].first)
        g.parallel.push_back(std::uint64_t(std::min(node, contacts[c].first)) << 32 |
                             std::max(node, contacts[c].first));
    begin = end;
  }
}

// Labels the current slice's runs of `g` as new nodes, keeps the voxels of
// the small flippable ones, and links them to the previous slice.
void add_slice(Graph& g, SliceReader& reader, const std::uint8_t* px, int w, std::int64_t max_voxels) {
  SliceRuns& cur = g.current;
  const int nu = reader.nu(), nv = reader.nv();
  // 2-D components: the inside 4-connected (runs of adjacent rows overlap),
  // the outside 8-connected (they may also touch at a corner).
  const int reach = g.inside ? 0 : 1;
  DisjointSets sets(cur.runs.size());
  for (int v = 1; v < nv; ++v)
    for_touching(cur.runs.data() + cur.row_first[v], cur.runs.data() + cur.row_first[v + 1],
                 cur.runs.data() + cur.row_first[v - 1], cur.runs.data() + cur.row_first[v], reach,
                 [&](const Run& a, const Run& b) {
                   sets.unite(static_cast<std::uint32_t>(&a - cur.runs.data()),
                              static_cast<std::uint32_t>(&b - cur.runs.data()));
                 });
  std::vector<std::uint32_t> node_of(cur.runs.size(), UINT32_MAX);
  const auto first_node = static_cast<std::uint32_t>(g.voxels.size());
  std::vector<std::uint8_t> on_border;
  const bool border_slice = w == 0 || w == reader.nw() - 1;
  for (int v = 0; v < nv; ++v)
    for (std::uint32_t r = cur.row_first[v]; r < cur.row_first[v + 1]; ++r) {
      Run& run = cur.runs[r];
      std::uint32_t& node = node_of[sets.find(r)];
      if (node == UINT32_MAX) {
        node = static_cast<std::uint32_t>(g.voxels.size());
        g.voxels.push_back(0);
        on_border.push_back(border_slice);
      }
      run.node = node;
      g.voxels[node] += run.u1 - run.u0 + 1;
      if (run.u0 == 0 || run.u1 == nu - 1 || v == 0 || v == nv - 1) on_border[node - first_node] = 1;
    }
  // A site may hold only voxels that may flip. A cross-section with one
  // that may not is dropped, not split: what would stay of it is mostly
  // still one piece touching both neighbouring slices, so it would still
  // carry the cycle. Its cycle then falls to the next smallest
  // cross-section, since a dropped node counts as infinitely large.
  g.eligible.resize(g.voxels.size(), 0);
  for (std::uint32_t n = first_node; n < g.voxels.size(); ++n)
    g.eligible[n] = !on_border[n - first_node] && g.voxels[n] <= max_voxels;
  for (int v = 0; v < nv; ++v)
    for (std::uint32_t r = cur.row_first[v]; r < cur.row_first[v + 1]; ++r) {
      const Run& run = cur.runs[r];
      if (!g.eligible[run.node]) continue;
      const std::uint8_t* row = px + std::size_t(nu) * v;
      bool flippable = true;
      for (int u = run.u0; u <= run.u1; ++u) flippable = flippable && (row[u] & kFlippable);
      if (!flippable) {
        g.eligible[run.node] = 0;
        g.sites.erase(run.node);
        continue;
      }
      std::vector<std::size_t>& site = g.sites[run.node];
      for (int u = run.u0; u <= run.u1; ++u) {
        site.push_back(reader.grid_index(u, v, w));
        cur.small.push_back({u, v, run.node});
      }
    }

  // Links to the previous slice: the inside through the voxel straight
  // below (6-adjacency across slices), the outside through the plus of
  // voxels below (18-adjacency: same row with a step of one, or the rows
  // either side without).
  if (w == 0) return;
  const SliceRuns& prev = g.previous;
  std::uint64_t last = ~std::uint64_t{0};
  auto link = [&](const Run& a, const Run& b) {
    const std::uint64_t key = std::uint64_t(std::min(a.node, b.node)) << 32 | std::max(a.node, b.node);
    if (key != last) g.edges.push_back(key);
    last = key;
  };
  for (int v = 0; v < nv; ++v) {
    const Run* a = cur.runs.data() + cur.row_first[v];
    const Run* a_end = cur.runs.data() + cur.row_first[v + 1];
    for (int dv = g.inside ? 0 : -1; dv <= (g.inside ? 0 : 1); ++dv) {
      if (v + dv < 0 || v + dv >= nv) continue;
      for_touching(a, a_end, prev.runs.data() + prev.row_first[v + dv], prev.runs.data() + prev.row_first[v + dv + 1],
                   dv == 0 ? reach : 0, link);
    }
  }
  add_parallel_contacts(g, cur.small, prev, nu, nv, false);
  add_parallel_contacts(g, prev.small, cur, nu, nv, true);
}

// The nodes that close a cycle when nodes are added largest first (a
// maximum spanning forest by node weight): each is the smallest eligible
// node of its cycle, and removing it breaks that cycle.
std::vector<std::uint32_t> cycle_breakers(Graph& g) {
  std::sort(g.edges.begin(), g.edges.end());
  g.edges.erase(std::unique(g.edges.begin(), g.edges.end()), g.edges.end());
  g.edges.insert(g.edges.end(), g.parallel.begin(), g.parallel.end());
  const std::size_t n = g.voxels.size();
  std::vector<std::uint32_t> first(n + 1, 0), adjacent(2 * g.edges.size());
  for (std::uint64_t e : g.edges) {
    ++first[(e >> 32) + 1];
    ++first[(e & 0xffffffffu) + 1];
  }
  for (std::size_t i = 1; i <= n; ++i) first[i] += first[i - 1];
  std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
  for (std::uint64_t e : g.edges) {
    const auto a = static_cast<std::uint32_t>(e >> 32), b = static_cast<std::uint32_t>(e & 0xffffffffu);
    adjacent[fill[a]++] = b;
    adjacent[fill[b]++] = a;
  }
  auto weight = [&](std::uint32_t node) {
    return g.eligible[node] ? g.voxels[node] : std::numeric_limits<std::int64_t>::max();
  };
  std::vector<std::uint32_t> order(n);
  for (std::uint32_t i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return weight(a) > weight(b); });
  DisjointSets sets(n);
  std::vector<std::uint8_t> added(n, 0);
  std::vector<std::uint32_t> out;
  for (std::uint32_t node : order) {
    added[node] = 1;
    bool closes = false;
    for (std::uint32_t k = first[node]; k < first[node + 1]; ++k) {
      const std::uint32_t other = adjacent[k];
      if (!added[other]) continue;
      if (sets.find(other) == sets.find(node))
        closes = true;
      else
        sets.unite(other, node);
    }
    if (closes && g.eligible[node]) out.push_back(node);
  }
  return out;
}

// Sweeps along `axis`; returns the cut sites (inside graph) and the fill
// sites (outside graph) of the graphs asked for.
std::array<std::vector<std::vector<std::size_t>>, 2> sweep(const SolidGrid& grid, int axis, std::int64_t max_voxels,
                                                           bool cuts, bool fills) {
  SliceReader reader(grid, axis);
  Graph inside_graph, outside_graph;
  inside_graph.inside = true;
  outside_graph.inside = false;
  for (int w = 0; w < reader.nw(); ++w) {
    const std::uint8_t* px = reader.slice(w);
    split_slice(px, reader.nu(), reader.nv(), inside_graph.current, outside_graph.current);
    if (cuts) add_slice(inside_graph, reader, px, w, max_voxels);
    if (fills) add_slice(outside_graph, reader, px, w, max_voxels);
    std::swap(inside_graph.previous, inside_graph.current);
    std::swap(outside_graph.previous, outside_graph.current);
  }
  std::array<std::vector<std::vector<std::size_t>>, 2> out;
  for (int k = 0; k < 2; ++k) {
    if (!(k == 0 ? cuts : fills)) continue;
    Graph& g = k == 0 ? inside_graph : outside_graph;
    for (std::uint32_t node : cycle_breakers(g)) out[k].push_back(std::move(g.sites.at(node)));
  }
  return out;
}

}  // namespace

std::vector<std::vector<std::size_t>> reeb_sweep_sites(const SolidGrid& grid, Repair repair, int axis,
                                                       std::int64_t max_voxels) {
  const bool cut = repair == Repair::kCut;
  return std::move(sweep(grid, axis, max_voxels, cut, !cut)[cut ? 0 : 1]);
}

std::vector<ReebSite> reeb_sweep_all_sites(const SolidGrid& grid, bool fills, bool cuts, std::int64_t max_voxels) {
  std::vector<ReebSite> sites;
  for (int axis = 0; axis < 3; ++axis) {
    auto [cut_sites, fill_sites] = sweep(grid, axis, max_voxels, cuts, fills);
    for (auto& v : fill_sites) sites.push_back({Repair::kFill, std::move(v)});
    for (auto& v : cut_sites) sites.push_back({Repair::kCut, std::move(v)});
  }
  for (ReebSite& s : sites) std::sort(s.voxels.begin(), s.voxels.end());
  std::sort(sites.begin(), sites.end(), [](const ReebSite& a, const ReebSite& b) {
    return a.repair != b.repair ? a.repair < b.repair : a.voxels < b.voxels;
  });
  sites.erase(
      std::unique(sites.begin(), sites.end(),
                  [](const ReebSite& a, const ReebSite& b) { return a.repair == b.repair && a.voxels == b.voxels; }),
      sites.end());
  return sites;
}

std::int64_t reeb_max_voxels(const HandleRemovalOptions& opts, double voxel_size_m) {
  if (opts.genus_target) return static_cast<std::int64_t>(std::numbers::pi * 32 * 32);
  const double loop_voxels = opts.max_loop_m / voxel_size_m;
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(4 * loop_voxels * loop_voxels / (4 * std::numbers::pi)));
}

}  // namespace holefill::handles::detail
