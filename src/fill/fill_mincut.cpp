// Minimum s-t cut labelling of UNSEEN voxels (see fill.h), solved with the
// Boykov-Kolmogorov augmenting-path algorithm (Boykov & Kolmogorov, "An
// Experimental Comparison of Min-Cut/Max-Flow Algorithms for Energy
// Minimization in Vision", PAMI 2004) on an implicit 6-connected grid.
//
// Why not Boost.Graph's boykov_kolmogorov_max_flow: with an explicit
// adjacency list it costs about 200 bytes per node; the bunny at 0.5 mm has
// ~10 M UNSEEN voxels, the dragon at 0.35 mm ~47 M. Here a node costs 21
// bytes: nodes live in 4x4x4 tiles (only tiles holding a node are
// allocated), so a neighbour's index is computed from the tile table
// instead of stored, and face capacities fit in a byte. Large problems go
// coarse to fine (see MinCutOptions::coarse_factor), so that the exact
// graph covers only the neighbourhood of the cut.
#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include "core/parallel.h"
#include "core/stopwatch.h"
#include "fill/fill.h"

namespace holefill::fill {
namespace {

using volume::Element;
using volume::Volume;

constexpr int kTileShift = 2;  // tiles of 4 cells a side
constexpr int kTile = 1 << kTileShift;
constexpr int kSlotsPerTile = kTile * kTile * kTile;
constexpr int kSlotShift = 3 * kTileShift;

// Voxel classes while building the graph.
constexpr std::uint8_t kSource = 0;  // outside: EMPTY, SEEN in front, beyond the border
constexpr std::uint8_t kSink = 1;    // inside: SEEN on or behind the surface
constexpr std::uint8_t kNode = 2;    // UNSEEN (in the box): to be labelled

// Trees of the BK algorithm.
constexpr std::uint8_t kFree = 0;
constexpr std::uint8_t kTreeS = 1;
constexpr std::uint8_t kTreeT = 2;
// parent_ values besides a direction 0..5 (the direction toward the parent).
constexpr std::uint8_t kTerminal = 6;
constexpr std::uint8_t kOrphan = 7;

// Directions: 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z; the opposite is d ^ 1.
constexpr std::array<int, 6> kDx{1, -1, 0, 0, 0, 0};
constexpr std::array<int, 6> kDy{0, 0, 1, -1, 0, 0};
constexpr std::array<int, 6> kDz{0, 0, 0, 0, 1, -1};

// Runs fn on `threads` worker threads (0 = all cores).
template <class Fn>
void in_arena(int threads, Fn fn) {
  tbb::task_arena arena(arena_threads(threads));
  arena.execute(fn);
}

// A maximum-flow problem on a 3-D grid of cells, 6-connected. Cells that
// are nodes live in allocated 4x4x4 tiles; every other cell is not part of
// the graph (its faces are folded into the terminal capacities). Solved by
// Boykov-Kolmogorov; afterwards the nodes in the source tree are exactly
// those reachable from the source in the residual graph.
class FlowGrid {
 public:
  explicit FlowGrid(Dims dims) : dims_(dims) {
    tdims_ = {(dims.x + kTile - 1) >> kTileShift, (dims.y + kTile - 1) >> kTileShift,
              (dims.z + kTile - 1) >> kTileShift};
    tile_base_.assign(static_cast<std::size_t>(tdims_.count()), -1);
  }

  // Step 1: mark the tiles that hold nodes (tile_base_ holds 0 for marked).
  void mark(int x, int y, int z) { tile_base_[tile_of(x, y, z)] = 0; }

  // Step 2: give every marked tile its 64 slots.
  void allocate() {
    for (std::size_t t = 0; t < tile_base_.size(); ++t) {
      if (tile_base_[t] < 0) continue;
      if (tiles_.size() >= static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() >> kSlotShift))
        throw InputError("min-cut: graph too large; limit it with a box or a coarser factor");
      tile_base_[t] = static_cast<std::int32_t>(tiles_.size() << kSlotShift);
      tiles_.push_back(static_cast<std::int64_t>(t));
    }
    const std::size_t slots = tiles_.size() << kSlotShift;
    neighbour_tile_.assign(tiles_.size() * 6, -1);
    for (std::size_t t = 0; t < tiles_.size(); ++t) {
      const std::int64_t tile = tiles_[t];
      const int tx = static_cast<int>(tile % tdims_.x);
      const int ty = static_cast<int>((tile / tdims_.x) % tdims_.y);
      const int tz = static_cast<int>(tile / (std::int64_t{tdims_.x} * tdims_.y));
      for (int d = 0; d < 6; ++d) {
        const int nx = tx + kDx[d], ny = ty + kDy[d], nz = tz + kDz[d];
        if (nx < 0 || ny < 0 || nz < 0 || nx >= tdims_.x || ny >= tdims_.y || nz >= tdims_.z) continue;
        neighbour_tile_[t * 6 + static_cast<std::size_t>(d)] =
            tile_base_[(std::int64_t{nz} * tdims_.y + ny) * tdims_.x + nx];
      }
    }
    rcap_.assign(slots, {0, 0, 0, 0, 0, 0});
    node_mask_.assign(slots, 0);
    tcap_.assign(slots, 0);
    touches_.assign(slots, 0);
    tree_.assign(slots, kFree);
    parent_.assign(slots, kOrphan);
    ts_.assign(slots, 0);
    dist_.assign(slots, 0);
    is_node_.assign(slots, 0);
  }

  // Step 3: nodes and capacities. The neighbour in direction d of a node
  // given capacity must be a node too.
  std::int32_t slot(int x, int y, int z) const { return tile_base_[tile_of(x, y, z)] + local_of(x, y, z); }
  bool has_tile(int x, int y, int z) const { return tile_base_[tile_of(x, y, z)] >= 0; }
  void make_node(std::int32_t s) {
    if (!is_node_[s]) {
      is_node_[s] = 1;
      ++nodes_;
    }
  }
  void add_capacity(std::int32_t s, int d, int cap) {
    rcap_[s][d] = static_cast<std::uint8_t>(rcap_[s][d] + cap);
    node_mask_[s] |= static_cast<std::uint8_t>(1u << d);
  }
  // Faces toward the source and the sink, n at a time (step 3 too). Until
  // finalize_terminals the counts live in ts_ and dist_, which the flow
  // only needs afterwards: that saves 8 bytes a slot at the peak.
  void add_terminal(std::int32_t s, bool source, int n) { (source ? ts_ : dist_)[s] += static_cast<std::uint32_t>(n); }
  // Step 3b: the terminal capacities. A node with faces toward both sends
  // the smaller count straight through: that flow is part of every cut.
  void finalize_terminals() {
    for (std::size_t s = 0; s < tcap_.size(); ++s) {
      const auto a = static_cast<std::int32_t>(ts_[s]), b = static_cast<std::int32_t>(dist_[s]);
      constant_flow_ += std::min(a, b);
      tcap_[s] = static_cast<std::int16_t>(a - b);
      touches_[s] = static_cast<std::uint8_t>((a > 0 ? 1 : 0) | (b > 0 ? 2 : 0));
      ts_[s] = dist_[s] = 0;
    }
  }
  bool touches_source(std::int32_t s) const { return touches_[s] & 1; }
  bool touches_sink(std::int32_t s) const { return touches_[s] & 2; }

  // Step 4. Returns the value of the minimum cut. The connected components
  // of the graph are independent problems, solved on `threads` threads
  // (0 = all cores); the result does not depend on the count. A component
  // of more than kSplitNodes nodes is first solved in slabs of tiles along
  // z, side by side, each slab's search confined to its own nodes (the flow
  // it finds is a flow of the whole component), then once over the whole
  // component from that flow. Any flow may start the search and the
  // residual graph's source side at the end is the same, so the labelling
  // and the flow's value equal those of one search.
  std::int64_t max_flow(int threads, const std::function<void(double)>& report) {
    active_flag_.assign(rcap_.size(), 0);
    std::vector<std::int32_t> order;
    std::vector<std::size_t> first;
    components(order, first);
    const std::size_t count = first.size() - 1;
    std::vector<std::int64_t> flows(count, 0);
    in_arena(threads, [&] {
      const int slabs = tbb::this_task_arena::max_concurrency();
      std::size_t large = 0;  // components are largest first
      while (slabs > 1 && large < count && first[large + 1] - first[large] > kSplitNodes) ++large;
      for (std::size_t c = 0; c < large; ++c) {
        const std::function<void(double)> none;
        flows[c] = max_flow_in_slabs(std::span(order).subspan(first[c], first[c + 1] - first[c]), slabs,
                                     c == 0 ? report : none);
      }
      tbb::parallel_for(
          tbb::blocked_range<std::size_t>(large, count, 1),
          [&](const tbb::blocked_range<std::size_t>& range) {
            for (std::size_t c = range.begin(); c != range.end(); ++c) {
              Search k;
              if (c == 0) k.report = report;  // the largest component stands for all
              max_flow_bk(k, std::span(order).subspan(first[c], first[c + 1] - first[c]), AnyPart{});
              flows[c] = k.flow;
            }
          },
          tbb::simple_partitioner());
    });
    std::int64_t flow = constant_flow_;
    for (const std::int64_t f : flows) flow += f;
    return flow;
  }
  bool source_side(std::int32_t s) const { return tree_[s] == kTreeS; }
  bool is_node(std::int32_t s) const { return is_node_[s] != 0; }

  std::int64_t nodes() const { return nodes_; }
  // Bytes held by the graph now.
  std::size_t bytes() const {
    auto held = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
    return held(tile_base_) + held(tiles_) + held(neighbour_tile_) + held(rcap_) + held(node_mask_) + held(tcap_) +
           held(touches_) + held(tree_) + held(parent_) + held(is_node_) + held(active_flag_) + held(ts_) + held(dist_) +
           held(part_of_tile_);
  }

 private:
  std::int64_t tile_of(int x, int y, int z) const {
    return (std::int64_t{z >> kTileShift} * tdims_.y + (y >> kTileShift)) * tdims_.x + (x >> kTileShift);
  }
  static int local_of(int x, int y, int z) {
    return ((z & (kTile - 1)) << (2 * kTileShift)) | ((y & (kTile - 1)) << kTileShift) | (x & (kTile - 1));
  }
  // The neighbour of node `slot` in direction d; only called where
  // node_mask_ says that neighbour is a node. Crossing into the next tile
  // flips the coordinate between 0 and kTile - 1 (an XOR) and takes that
  // tile's first slot from the table (no division on the hot path).
  std::int32_t neighbour(std::int32_t slot, int d) const {
    const int local = slot & (kSlotsPerTile - 1);
    const int shift = (d >> 1) * kTileShift;
    const int coord = (local >> shift) & (kTile - 1);
    const int step = (d & 1) ? -1 : 1;
    if (coord + step >= 0 && coord + step < kTile) return slot + step * (1 << shift);
    return neighbour_tile_[static_cast<std::size_t>(slot >> kSlotShift) * 6 + d] + (local ^ ((kTile - 1) << shift));
  }

  // ---- Boykov-Kolmogorov ---------------------------------------------------
  // The state of one search: components of the graph are searched apart
  // (each touches only its own nodes, so searches run side by side).
  struct Search {
    std::vector<std::int32_t> active, orphans;
    std::uint32_t time = 0;
    std::int64_t flow = 0;
    std::function<void(double)> report;
  };

  // Which neighbours a search may use: any (AnyPart), or only those in the
  // same slab of tiles (SamePart, part_of_tile_ per allocated tile).
  struct AnyPart {
    bool operator()(std::int32_t, std::int32_t) const { return true; }
  };
  struct SamePart {
    const std::uint16_t* part_of_tile;
    bool operator()(std::int32_t p, std::int32_t q) const {
      return part_of_tile[p >> kSlotShift] == part_of_tile[q >> kSlotShift];
    }
  };
  // Above this many nodes, a component is solved in slabs first.
  static constexpr std::size_t kSplitNodes = 200'000;

  // The tile row (z) of a slot.
  std::int64_t tile_z(std::int32_t s) const {
    return tiles_[static_cast<std::size_t>(s >> kSlotShift)] / (std::int64_t{tdims_.x} * tdims_.y);
  }

  // One component (`nodes` in slot order, hence by tile row) in `slabs`
  // slabs of whole tile rows with about as many nodes each, side by side,
  // then whole (see max_flow). Returns the component's flow.
  std::int64_t max_flow_in_slabs(std::span<const std::int32_t> nodes, int slabs,
                                 const std::function<void(double)>& report) {
    std::vector<std::size_t> bounds{0};
    for (int j = 1; j < slabs; ++j) {
      std::size_t b = std::max(bounds.back(), nodes.size() * static_cast<std::size_t>(j) / static_cast<std::size_t>(slabs));
      while (b > 0 && b < nodes.size() && tile_z(nodes[b]) == tile_z(nodes[b - 1])) ++b;
      bounds.push_back(b);
    }
    bounds.push_back(nodes.size());
    part_of_tile_.resize(tiles_.size());
    for (std::size_t j = 0; j + 1 < bounds.size(); ++j)
      for (std::size_t i = bounds[j]; i < bounds[j + 1]; ++i)
        part_of_tile_[static_cast<std::size_t>(nodes[i] >> kSlotShift)] = static_cast<std::uint16_t>(j);
    std::vector<std::int64_t> flows(bounds.size() - 1, 0);
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, flows.size(), 1),
        [&](const tbb::blocked_range<std::size_t>& range) {
          for (std::size_t j = range.begin(); j != range.end(); ++j) {
            Search k;
            if (j == 0 && report) k.report = [&](double t) { report(0.5 * t); };
            max_flow_bk(k, nodes.subspan(bounds[j], bounds[j + 1] - bounds[j]), SamePart{part_of_tile_.data()});
            flows[j] = k.flow;
          }
        },
        tbb::simple_partitioner());
    for (const std::int32_t s : nodes) {
      tree_[s] = kFree;
      parent_[s] = kOrphan;
      ts_[s] = dist_[s] = 0;
    }
    Search k;
    if (report) k.report = [&](double t) { report(0.5 + 0.5 * t); };
    max_flow_bk(k, nodes, AnyPart{});
    std::int64_t flow = k.flow;
    for (const std::int64_t f : flows) flow += f;
    return flow;
  }

  // The nodes grouped by connected component (each group in slot order),
  // largest component first; first[c] .. first[c + 1] is component c.
  void components(std::vector<std::int32_t>& order, std::vector<std::size_t>& first) {
    std::vector<std::int32_t> stack;
    std::vector<std::pair<std::size_t, std::size_t>> spans;  // (size, begin) per component
    order.clear();
    order.reserve(static_cast<std::size_t>(nodes_));
    for (std::int32_t s = 0; s < static_cast<std::int32_t>(rcap_.size()); ++s) {
      if (!is_node_[s] || active_flag_[s]) continue;
      const std::size_t begin = order.size();
      active_flag_[s] = 1;  // visited
      stack.push_back(s);
      while (!stack.empty()) {
        const std::int32_t u = stack.back();
        stack.pop_back();
        order.push_back(u);
        for (int d = 0; d < 6; ++d) {
          if (!(node_mask_[u] >> d & 1)) continue;
          const std::int32_t q = neighbour(u, d);
          if (!active_flag_[q]) {
            active_flag_[q] = 1;
            stack.push_back(q);
          }
        }
      }
      std::sort(order.begin() + static_cast<std::ptrdiff_t>(begin), order.end());
      spans.emplace_back(order.size() - begin, begin);
    }
    for (const std::int32_t u : order) active_flag_[u] = 0;
    std::stable_sort(spans.begin(), spans.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    std::vector<std::int32_t> sorted;
    sorted.reserve(order.size());
    first.assign(1, 0);
    for (const auto& [size, begin] : spans) {
      sorted.insert(sorted.end(), order.begin() + static_cast<std::ptrdiff_t>(begin),
                    order.begin() + static_cast<std::ptrdiff_t>(begin + size));
      first.push_back(sorted.size());
    }
    order = std::move(sorted);
  }

  // True if the edge from p toward its neighbour in direction d can carry
  // flow in the direction the tree of p grows (S: p -> q; T: q -> p).
  bool tree_edge_open(std::int32_t p, int d, std::int32_t q, std::uint8_t tree) const {
    return tree == kTreeS ? rcap_[p][d] > 0 : rcap_[q][d ^ 1] > 0;
  }

  void activate(Search& k, std::int32_t s) {
    if (!active_flag_[s]) {
      active_flag_[s] = 1;
      k.active.push_back(s);
    }
  }

  // Solves the component whose nodes (in slot order) are `nodes`, using
  // only the edges between nodes that `same_part` joins.
  template <class Part>
  void max_flow_bk(Search& k, std::span<const std::int32_t> nodes, Part same_part) {
    // First the paths of two nodes, source -> s -> q -> sink, pushed
    // directly: most of the cut runs right along the terminals, and BK
    // would find each of these through its trees at far greater cost. Any
    // flow may start the search; the residual graph's source side at the
    // end is the same.
    for (const std::int32_t s : nodes) {
      if (tcap_[s] <= 0) continue;
      for (int d = 0; d < 6 && tcap_[s] > 0; ++d) {
        if (!(node_mask_[s] >> d & 1) || rcap_[s][d] == 0) continue;
        const std::int32_t q = neighbour(s, d);
        if (tcap_[q] >= 0 || !same_part(s, q)) continue;
        const int f =
            std::min({static_cast<int>(tcap_[s]), -static_cast<int>(tcap_[q]), static_cast<int>(rcap_[s][d])});
        tcap_[s] = static_cast<std::int16_t>(tcap_[s] - f);
        tcap_[q] = static_cast<std::int16_t>(tcap_[q] + f);
        rcap_[s][d] = static_cast<std::uint8_t>(rcap_[s][d] - f);
        rcap_[q][d ^ 1] = static_cast<std::uint8_t>(rcap_[q][d ^ 1] + f);
        k.flow += f;
      }
    }
    for (const std::int32_t s : nodes) {
      if (tcap_[s] == 0) continue;
      tree_[s] = tcap_[s] > 0 ? kTreeS : kTreeT;
      parent_[s] = kTerminal;
      dist_[s] = 1;
      activate(k, s);
    }
    std::size_t head = 0;
    std::int32_t current = -1;
    std::int64_t iterations = 0;
    while (true) {
      std::int32_t p = current;
      current = -1;
      if (p < 0 || tree_[p] == kFree) {
        p = -1;
        while (head < k.active.size()) {
          const std::int32_t s = k.active[head++];
          active_flag_[s] = 0;
          if (tree_[s] != kFree) {
            p = s;
            break;
          }
        }
        if (head > (1u << 20) && head * 2 > k.active.size()) {
          k.active.erase(k.active.begin(), k.active.begin() + static_cast<std::ptrdiff_t>(head));
          head = 0;
        }
        if (p < 0) break;
      }
      // Growth.
      const std::uint8_t tree = tree_[p];
      int meet_d = -1;
      std::int32_t meet_q = -1;
      for (int d = 0; d < 6; ++d) {
        if (!(node_mask_[p] >> d & 1)) continue;
        const std::int32_t q = neighbour(p, d);
        if (!tree_edge_open(p, d, q, tree) || !same_part(p, q)) continue;
        if (tree_[q] == kFree) {
          tree_[q] = tree;
          parent_[q] = static_cast<std::uint8_t>(d ^ 1);
          ts_[q] = ts_[p];
          dist_[q] = dist_[p] + 1;
          activate(k, q);
        } else if (tree_[q] != tree) {
          meet_d = d;
          meet_q = q;
          break;
        } else if (ts_[q] <= ts_[p] && dist_[q] > dist_[p]) {
          parent_[q] = static_cast<std::uint8_t>(d ^ 1);
          ts_[q] = ts_[p];
          dist_[q] = dist_[p] + 1;
        }
      }
      if (meet_d < 0) continue;
      ++k.time;
      if (tree == kTreeS) {
        augment(k, p, meet_d, meet_q);
      } else {
        augment(k, meet_q, meet_d ^ 1, p);
      }
      adopt(k, same_part);
      current = p;  // p may still have unexplored open edges
      if ((++iterations & 0xFFFF) == 0 && k.report) k.report(std::min(1.0, double(head) / double(k.active.size())));
    }
  }

  // Pushes the bottleneck along source -> ... -> a -(d)-> b -> ... -> sink.
  void augment(Search& k, std::int32_t a, int d, std::int32_t b) {
    int f = rcap_[a][d];
    std::int32_t u = a;
    while (parent_[u] != kTerminal) {
      const std::int32_t pu = neighbour(u, parent_[u]);
      f = std::min<int>(f, rcap_[pu][parent_[u] ^ 1]);
      u = pu;
    }
    f = std::min<int>(f, tcap_[u]);
    u = b;
    while (parent_[u] != kTerminal) {
      f = std::min<int>(f, rcap_[u][parent_[u]]);
      u = neighbour(u, parent_[u]);
    }
    f = std::min<int>(f, -tcap_[u]);

    rcap_[a][d] = static_cast<std::uint8_t>(rcap_[a][d] - f);
    rcap_[b][d ^ 1] = static_cast<std::uint8_t>(rcap_[b][d ^ 1] + f);
    u = a;
    while (parent_[u] != kTerminal) {
      const int pd = parent_[u];
      const std::int32_t pu = neighbour(u, pd);
      rcap_[pu][pd ^ 1] = static_cast<std::uint8_t>(rcap_[pu][pd ^ 1] - f);
      rcap_[u][pd] = static_cast<std::uint8_t>(rcap_[u][pd] + f);
      if (rcap_[pu][pd ^ 1] == 0) make_orphan(k, u);
      u = pu;
    }
    tcap_[u] = static_cast<std::int16_t>(tcap_[u] - f);
    if (tcap_[u] == 0) make_orphan(k, u);
    u = b;
    while (parent_[u] != kTerminal) {
      const int pd = parent_[u];
      const std::int32_t pu = neighbour(u, pd);
      rcap_[u][pd] = static_cast<std::uint8_t>(rcap_[u][pd] - f);
      rcap_[pu][pd ^ 1] = static_cast<std::uint8_t>(rcap_[pu][pd ^ 1] + f);
      if (rcap_[u][pd] == 0) make_orphan(k, u);
      u = pu;
    }
    tcap_[u] = static_cast<std::int16_t>(tcap_[u] + f);
    if (tcap_[u] == 0) make_orphan(k, u);
    k.flow += f;
  }

  void make_orphan(Search& k, std::int32_t u) {
    parent_[u] = kOrphan;
    k.orphans.push_back(u);
  }

  // Finds each orphan a new parent in its tree whose path to the terminal is
  // intact, or frees it (and orphans its children).
  template <class Part>
  void adopt(Search& k, Part same_part) {
    for (std::size_t i = 0; i < k.orphans.size(); ++i) {
      const std::int32_t p = k.orphans[i];
      const std::uint8_t tree = tree_[p];
      int best_d = -1;
      std::uint32_t best_dist = std::numeric_limits<std::uint32_t>::max();
      for (int d = 0; d < 6; ++d) {
        if (!(node_mask_[p] >> d & 1)) continue;
        const std::int32_t q = neighbour(p, d);
        if (tree_[q] != tree || !same_part(p, q)) continue;
        // The edge q -> p (tree S) or p -> q (tree T) must be open.
        if (tree == kTreeS ? rcap_[q][d ^ 1] == 0 : rcap_[p][d] == 0) continue;
        std::uint32_t depth = 0;
        std::int32_t j = q;
        bool rooted = false;
        while (true) {
          if (ts_[j] == k.time) {
            depth += dist_[j];
            rooted = true;
            break;
          }
          ++depth;
          if (parent_[j] == kTerminal) {
            ts_[j] = k.time;
            dist_[j] = 1;
            rooted = true;
            break;
          }
          if (parent_[j] == kOrphan) break;
          j = neighbour(j, parent_[j]);
        }
        if (!rooted) continue;
        if (depth < best_dist) {
          best_dist = depth;
          best_d = d;
        }
        for (j = q; ts_[j] != k.time; j = neighbour(j, parent_[j])) {
          ts_[j] = k.time;
          dist_[j] = depth--;
        }
      }
      if (best_d >= 0) {
        parent_[p] = static_cast<std::uint8_t>(best_d);
        ts_[p] = k.time;
        dist_[p] = best_dist + 1;
        continue;
      }
      for (int d = 0; d < 6; ++d) {
        if (!(node_mask_[p] >> d & 1)) continue;
        const std::int32_t q = neighbour(p, d);
        if (tree_[q] != tree || !same_part(p, q)) continue;
        if (tree == kTreeS ? rcap_[q][d ^ 1] > 0 : rcap_[p][d] > 0) activate(k, q);
        if (parent_[q] != kTerminal && parent_[q] != kOrphan && parent_[q] == (d ^ 1)) make_orphan(k, q);
      }
      tree_[p] = kFree;
    }
    k.orphans.clear();
  }

  Dims dims_, tdims_;
  std::vector<std::int32_t> tile_base_;            // per tile: first slot, or -1
  std::vector<std::int64_t> tiles_;                // allocated tiles, in slot order
  std::vector<std::int32_t> neighbour_tile_;       // per allocated tile and direction: that tile's first slot, or -1
  std::vector<std::array<std::uint8_t, 6>> rcap_;  // residual capacity toward each neighbour
  std::vector<std::uint8_t> node_mask_;            // bit d: the neighbour in direction d is a node
  std::vector<std::int16_t> tcap_;                 // residual terminal capacity: > 0 source, < 0 sink
  std::vector<std::uint8_t> touches_;              // bit 0: a face toward the source, bit 1: toward the sink
  std::vector<std::uint8_t> tree_, parent_, is_node_, active_flag_;
  std::vector<std::uint32_t> ts_, dist_;
  std::vector<std::uint16_t> part_of_tile_;  // per allocated tile: its slab (max_flow_in_slabs)
  std::int64_t constant_flow_ = 0, nodes_ = 0;
};

// The classes of a volume's voxels for the cut, as runs per line: every
// line (y, z) is a list of maximal runs of one class, closed by a sentinel
// run that begins at dims.x. Runs make the graph's construction cost
// O(runs + nodes) instead of O(voxels): most UNSEEN voxels lie in long runs
// deep inside the object or out in space no line of sight crossed.
struct ClassRun {
  std::uint32_t begin : 28;  // read as int (a bit-field narrower than int promotes to int)
  std::uint32_t cls : 4;
};
static_assert(sizeof(ClassRun) == 4);
static_assert(volume::kMaxDimension < (1 << 28));
inline ClassRun class_run(std::int32_t begin, std::uint8_t cls) { return {static_cast<std::uint32_t>(begin), cls}; }

// kSource, kSink and kNode, and for UNSEEN voxels that the coarse cut
// labelled (outside the refined blocks): on the outside (a source for the
// exact graph, EMPTY afterwards) or the inside (a sink, left UNSEEN).
constexpr std::uint8_t kUnseenOut = 3;
constexpr std::uint8_t kUnseenIn = 4;
constexpr bool is_source(std::uint8_t cls) { return cls == kSource || cls == kUnseenOut; }

class ClassLines {
 public:
  ClassLines() = default;
  // Builds every line by calling make(y, z, out), which appends the runs of
  // line (y, z) (without the sentinel) to out; slices in parallel.
  template <class Make>
  ClassLines(Dims dims, int threads, Make make) : dims_(dims) {
    border_[1] = class_run(dims.x, kSource);
    std::vector<std::vector<ClassRun>> slabs(static_cast<std::size_t>(dims.z));
    std::vector<std::vector<std::uint32_t>> counts(static_cast<std::size_t>(dims.z));
    in_arena(threads, [&] {
      tbb::parallel_for(0, dims.z, [&](int z) {
        auto& runs = slabs[static_cast<std::size_t>(z)];
        auto& n = counts[static_cast<std::size_t>(z)];
        n.resize(static_cast<std::size_t>(dims.y));
        for (int y = 0; y < dims.y; ++y) {
          const std::size_t before = runs.size();
          make(y, z, runs);
          runs.push_back(class_run(dims.x, kSource));  // sentinel
          n[static_cast<std::size_t>(y)] = static_cast<std::uint32_t>(runs.size() - before);
        }
      });
    });
    std::size_t total = 0;
    for (const auto& slab : slabs) total += slab.size();
    runs_.reserve(total);
    first_.reserve(static_cast<std::size_t>(dims.y) * dims.z + 1);
    for (int z = 0; z < dims.z; ++z) {
      std::size_t at = runs_.size();
      for (const std::uint32_t n : counts[static_cast<std::size_t>(z)]) {
        first_.push_back(at);
        at += n;
      }
      runs_.insert(runs_.end(), slabs[static_cast<std::size_t>(z)].begin(), slabs[static_cast<std::size_t>(z)].end());
      slabs[static_cast<std::size_t>(z)] = {};
    }
    first_.push_back(runs_.size());
  }

  // The runs of line (y, z) with their sentinel; lines beyond the border
  // are one source run.
  std::span<const ClassRun> line(int y, int z) const {
    if (y < 0 || z < 0 || y >= dims_.y || z >= dims_.z) return border_;
    const std::size_t i = static_cast<std::size_t>(y) + static_cast<std::size_t>(dims_.y) * z;
    return {runs_.data() + first_[i], first_[i + 1] - first_[i]};
  }
  bool has_node(int y, int z) const {
    for (const ClassRun& r : line(y, z))
      if (r.cls == kNode) return true;
    return false;
  }
  std::size_t bytes() const { return runs_.capacity() * sizeof(ClassRun) + first_.capacity() * sizeof(first_[0]); }

 private:
  Dims dims_;
  std::vector<ClassRun> runs_;
  std::vector<std::size_t> first_;  // per line: its first run; one more at the end
  std::array<ClassRun, 2> border_{class_run(0, kSource), class_run(0, kSource)};  // a line beyond the border
};

// Appends a run of class cls at x to `out`, merged with the run before it
// (from `first` on) if that has the same class.
inline void append_run(std::vector<ClassRun>& out, std::size_t first, std::int32_t x, std::uint8_t cls) {
  if (out.size() == first || out.back().cls != cls) out.push_back(class_run(x, cls));
}

// Visits every face of the grid that has a node on at least one side, once,
// in the box's lines (and the faces between them and their neighbours):
//   v.node_run(y, z, a, b): the nodes [a, b) of line (y, z), once each;
//   v.terminal(y, z, a, b, source): each node [a, b) of line (y, z) has one
//     face toward the source (source = true) or the sink;
//   v.link(axis, y, z, a, b): each node [a, b) of line (y, z) has a face
//     toward the node after it along axis (0 x, 1 y, 2 z).
// Beyond the grid's border is source. Lines of one z are visited in order,
// slices in order.
template <class Visitor>
void visit_faces(const ClassLines& lines, Dims dims, const Box& box, Visitor& v) {
  // Faces between line (y, z) (lower) and the next line along axis.
  auto between = [&](int axis, int y, int z) {
    const int y2 = axis == 1 ? y + 1 : y, z2 = axis == 2 ? z + 1 : z;
    const auto lo = lines.line(y, z), hi = lines.line(y2, z2);
    std::size_t i = 0, j = 0;
    std::int32_t x = 0;
    while (x < dims.x) {
      const std::int32_t end = std::min(lo[i + 1].begin, hi[j + 1].begin);
      const auto a = static_cast<std::uint8_t>(lo[i].cls), b = static_cast<std::uint8_t>(hi[j].cls);
      if (a == kNode && b == kNode)
        v.link(axis, y, z, x, end);
      else if (a == kNode)
        v.terminal(y, z, x, end, is_source(b));
      else if (b == kNode)
        v.terminal(y2, z2, x, end, is_source(a));
      x = end;
      if (lo[i + 1].begin == end) ++i;
      if (hi[j + 1].begin == end) ++j;
    }
  };
  for (int z = box.z0 - 1; z <= box.z1; ++z) {
    for (int y = box.y0 - 1; y <= box.y1; ++y) {
      const bool here = y >= box.y0 && z >= box.z0 && lines.has_node(y, z);
      if (here) {
        const auto runs = lines.line(y, z);
        for (std::size_t i = 0; i + 1 < runs.size(); ++i) {
          if (runs[i].cls != kNode) continue;
          const std::int32_t a = runs[i].begin, b = runs[i + 1].begin;
          v.node_run(y, z, a, b);
          v.terminal(y, z, a, a + 1, i == 0 || is_source(static_cast<std::uint8_t>(runs[i - 1].cls)));
          v.terminal(y, z, b - 1, b, i + 2 == runs.size() || is_source(static_cast<std::uint8_t>(runs[i + 1].cls)));
          if (b - a > 1) v.link(0, y, z, a, b - 1);
        }
      }
      // Toward y + 1 (within this slice) and toward z + 1.
      if (z >= box.z0 && (here || (y + 1 <= box.y1 && lines.has_node(y + 1, z)))) between(1, y, z);
      if (y >= box.y0 && (here || (z + 1 <= box.z1 && lines.has_node(y, z + 1)))) between(2, y, z);
    }
  }
}

// Visitors of visit_faces that build a FlowGrid whose cells are blocks of
// f^3 voxels (f = 1: the voxels). MarkTiles: the tiles that hold nodes.
struct MarkTiles {
  FlowGrid& grid;
  int f;
  void node_run(int y, int z, std::int32_t a, std::int32_t b) {
    for (std::int32_t c = a / f; c <= (b - 1) / f; ++c) grid.mark(c, y / f, z / f);
  }
  void terminal(int, int, std::int32_t, std::int32_t, bool) {}
  void link(int, int, int, std::int32_t, std::int32_t) {}
};

// Every voxel a node, every face a capacity of 1.
struct ExactGraph {
  FlowGrid& grid;
  void node_run(int y, int z, std::int32_t a, std::int32_t b) {
    for (std::int32_t x = a; x < b; ++x) grid.make_node(grid.slot(x, y, z));
  }
  void terminal(int y, int z, std::int32_t a, std::int32_t b, bool source) {
    for (std::int32_t x = a; x < b; ++x) grid.add_terminal(grid.slot(x, y, z), source, 1);
  }
  void link(int axis, int y, int z, std::int32_t a, std::int32_t b) {
    const int dx = axis == 0, dy = axis == 1, dz = axis == 2;
    for (std::int32_t x = a; x < b; ++x) {
      grid.add_capacity(grid.slot(x, y, z), 2 * axis, 1);
      grid.add_capacity(grid.slot(x + dx, y + dy, z + dz), 2 * axis + 1, 1);
    }
  }
};

// The nodes of a block are one node: faces inside a block tie its voxels
// together, faces between blocks add up to the capacities.
struct BlockGraph {
  FlowGrid& grid;
  int f;
  // Calls fn(block column, voxels of [a, b) in it) for the blocks [a, b) crosses.
  template <class Fn>
  void blocks(std::int32_t a, std::int32_t b, Fn fn) const {
    for (std::int32_t c = a / f; c <= (b - 1) / f; ++c) fn(c, std::min(b, (c + 1) * f) - std::max(a, c * f));
  }
  void node_run(int y, int z, std::int32_t a, std::int32_t b) {
    blocks(a, b, [&](std::int32_t c, int) { grid.make_node(grid.slot(c, y / f, z / f)); });
  }
  void terminal(int y, int z, std::int32_t a, std::int32_t b, bool source) {
    blocks(a, b, [&](std::int32_t c, int n) { grid.add_terminal(grid.slot(c, y / f, z / f), source, n); });
  }
  void link(int axis, int y, int z, std::int32_t a, std::int32_t b) {
    if (axis == 0) {
      // Voxel x links to x + 1; a face between blocks where x + 1 is a
      // multiple of f.
      for (std::int32_t next = (a / f + 1) * f; next - 1 < b; next += f) {
        grid.add_capacity(grid.slot(next / f - 1, y / f, z / f), 0, 1);
        grid.add_capacity(grid.slot(next / f, y / f, z / f), 1, 1);
      }
      return;
    }
    const int along = axis == 1 ? y : z;
    if ((along + 1) % f != 0) return;  // inside a block
    const int y2 = (axis == 1 ? y + 1 : y) / f, z2 = (axis == 2 ? z + 1 : z) / f;
    blocks(a, b, [&](std::int32_t c, int n) {
      grid.add_capacity(grid.slot(c, y / f, z / f), 2 * axis, n);
      grid.add_capacity(grid.slot(c, y2, z2), 2 * axis + 1, n);
    });
  }
};

// The cut problem of fill.h on a volume, exact or coarse to fine.
class VolumeCut {
 public:
  VolumeCut(Volume& volume, const MinCutOptions& opts) : volume_(volume), opts_(opts), dims_(volume.dims()) {
    box_ = opts.box ? intersect(*opts.box, Box::of(dims_)) : Box::of(dims_);
  }

  MinCutStats run() {
    MinCutStats stats;
    if (box_.is_empty()) return stats;
    Stopwatch clock;
    base_ = classify();
    stats.unseen = count_nodes(base_);
    int f = opts_.coarse_factor;
    if (f == 0) f = stats.unseen > kExactLimit ? 4 : 1;
    stats.coarse_factor = f;
    report(0.05);
    if (f > 1) {
      factor_ = f;
      cdims_ = {(dims_.x + f - 1) / f, (dims_.y + f - 1) / f, (dims_.z + f - 1) / f};
      stats.coarse_nodes = solve_coarse(stats);
      choose_refined_blocks();
      fine_ = refine();
      base_ = {};  // the exact problem needs only the refined classes
    }
    stats.coarse_s = clock.lap();
    const ClassLines& fine_lines = f > 1 ? fine_ : base_;
    FlowGrid fine(dims_);
    build(fine, fine_lines, 1);
    stats.nodes = fine.nodes();
    stats.graph_bytes = std::max(stats.graph_bytes, fine.bytes() + fine_lines.bytes());
    stats.build_s = clock.lap();
    stats.cut_faces = fine.max_flow(opts_.threads, [&](double t) { report(0.55 + 0.35 * t); });
    stats.graph_bytes = std::max(stats.graph_bytes, fine.bytes() + fine_lines.bytes());
    stats.flow_s = clock.lap();
    stats.outside = relabel(fine, fine_lines);
    stats.relabel_s = clock.lap();
    report(1.0);
    return stats;
  }

 private:
  void report(double fraction) const {
    if (opts_.progress) opts_.progress("min-cut", fraction);
  }

  // The class of every voxel: EMPTY and SEEN in front are source, SEEN on
  // or behind the surface sink, UNSEEN a node in the box and sink outside.
  ClassLines classify() const {
    return ClassLines(dims_, opts_.threads, [&](int y, int z, std::vector<ClassRun>& out) {
      thread_local std::vector<volume::SideRun> sides;
      sides.clear();
      volume_.encoded_line(y, z).side_runs(sides);
      const bool in_box = y >= box_.y0 && y <= box_.y1 && z >= box_.z0 && z <= box_.z1;
      const std::size_t first = out.size();
      for (std::size_t i = 0; i < sides.size(); ++i) {
        const std::int32_t a = sides[i].begin, b = i + 1 < sides.size() ? sides[i + 1].begin : dims_.x;
        switch (sides[i].side) {
          case volume::Side::kEmpty:
          case volume::Side::kFront: append_run(out, first, a, kSource); break;
          case volume::Side::kBehind: append_run(out, first, a, kSink); break;
          case volume::Side::kUnseen: {
            if (!in_box || b <= box_.x0 || a > box_.x1) {
              append_run(out, first, a, kSink);
              break;
            }
            const std::int32_t na = std::max(a, box_.x0), nb = std::min(b, box_.x1 + 1);
            if (a < na) append_run(out, first, a, kSink);
            append_run(out, first, na, kNode);
            if (nb < b) append_run(out, first, nb, kSink);
            break;
          }
        }
      }
    });
  }

  std::int64_t count_nodes(const ClassLines& lines) const {
    std::int64_t n = 0;
    for (int z = box_.z0; z <= box_.z1; ++z)
      for (int y = box_.y0; y <= box_.y1; ++y) {
        const auto runs = lines.line(y, z);
        for (std::size_t i = 0; i + 1 < runs.size(); ++i)
          if (runs[i].cls == kNode) n += runs[i + 1].begin - runs[i].begin;
      }
    return n;
  }

  // Builds the graph of `lines` in `grid`, whose cells are blocks of f^3
  // voxels (f = 1: the voxels): the nodes of a block are one node, faces
  // inside a block tie its voxels together, faces between blocks are the
  // capacities. Two passes: the tiles that hold nodes, then the capacities.
  void build(FlowGrid& grid, const ClassLines& lines, int f) const {
    MarkTiles mark{grid, f};
    visit_faces(lines, dims_, box_, mark);
    grid.allocate();
    report(f > 1 ? 0.1 : 0.4);
    if (f == 1) {
      ExactGraph exact{grid};
      visit_faces(lines, dims_, box_, exact);
    } else {
      BlockGraph blocks{grid, f};
      visit_faces(lines, dims_, box_, blocks);
    }
    grid.finalize_terminals();
  }

  // Solves the problem with the UNSEEN voxels of each block as one node
  // (capacities: the fine faces between them); records per block its label
  // and whether it touches the source and the sink.
  std::int64_t solve_coarse(MinCutStats& stats) {
    FlowGrid coarse(cdims_);
    build(coarse, base_, factor_);
    coarse.max_flow(opts_.threads, [&](double t) { report(0.15 + 0.15 * t); });
    const std::size_t cells = static_cast<std::size_t>(cdims_.count());
    stats.graph_bytes = coarse.bytes() + base_.bytes() + cells * 2;
    // 0 no UNSEEN, 1 inside, 2 outside; bit 2: touches the source, bit 3: the sink.
    coarse_label_.assign(cells, 0);
    for (int cz = 0; cz < cdims_.z; ++cz)
      for (int cy = 0; cy < cdims_.y; ++cy)
        for (int cx = 0; cx < cdims_.x; ++cx) {
          if (!coarse.has_tile(cx, cy, cz)) continue;
          const std::int32_t s = coarse.slot(cx, cy, cz);
          if (!coarse.is_node(s)) continue;
          std::uint8_t label = coarse.source_side(s) ? 2 : 1;
          if (coarse.touches_source(s)) label |= 4;
          if (coarse.touches_sink(s)) label |= 8;
          coarse_label_[(static_cast<std::size_t>(cz) * cdims_.y + cy) * cdims_.x + cx] = label;
        }
    return coarse.nodes();
  }

  // Blocks solved exactly: those whose UNSEEN voxels touch both terminals,
  // those on the wrong side of a terminal they touch, and those next to a
  // block of the other label; then one block more all round.
  void choose_refined_blocks() {
    const std::size_t cells = coarse_label_.size();
    std::vector<std::uint8_t> seed(cells, 0);
    for (int cz = 0; cz < cdims_.z; ++cz)
      for (int cy = 0; cy < cdims_.y; ++cy)
        for (int cx = 0; cx < cdims_.x; ++cx) {
          const std::size_t cell = (static_cast<std::size_t>(cz) * cdims_.y + cy) * cdims_.x + cx;
          const std::uint8_t label = coarse_label_[cell];
          if (!label) continue;
          const int side = label & 3;
          const bool touches_source = label & 4, touches_sink = label & 8;
          bool refine =
              (touches_source && touches_sink) || (side == 2 && touches_sink) || (side == 1 && touches_source);
          for (int d = 0; d < 6 && !refine; ++d) {
            const int nx = cx + kDx[d], ny = cy + kDy[d], nz = cz + kDz[d];
            if (nx < 0 || ny < 0 || nz < 0 || nx >= cdims_.x || ny >= cdims_.y || nz >= cdims_.z) continue;
            const std::uint8_t other = coarse_label_[(static_cast<std::size_t>(nz) * cdims_.y + ny) * cdims_.x + nx];
            refine = other && (other & 3) != side;
          }
          seed[cell] = refine;
        }
    refined_.assign(cells, 0);
    for (int cz = 0; cz < cdims_.z; ++cz)
      for (int cy = 0; cy < cdims_.y; ++cy)
        for (int cx = 0; cx < cdims_.x; ++cx) {
          if (!seed[(static_cast<std::size_t>(cz) * cdims_.y + cy) * cdims_.x + cx]) continue;
          for (int z = std::max(0, cz - 1); z <= std::min(cdims_.z - 1, cz + 1); ++z)
            for (int y = std::max(0, cy - 1); y <= std::min(cdims_.y - 1, cy + 1); ++y)
              for (int x = std::max(0, cx - 1); x <= std::min(cdims_.x - 1, cx + 1); ++x)
                refined_[(static_cast<std::size_t>(z) * cdims_.y + y) * cdims_.x + x] = 1;
        }
  }

  // The classes of the exact problem: nodes in refined blocks stay nodes,
  // the others take their block's label.
  ClassLines refine() const {
    const int f = factor_;
    return ClassLines(dims_, opts_.threads, [&](int y, int z, std::vector<ClassRun>& out) {
      const auto runs = base_.line(y, z);
      const std::size_t first = out.size();
      const std::size_t row = (static_cast<std::size_t>(z / f) * cdims_.y + y / f) * cdims_.x;
      for (std::size_t i = 0; i + 1 < runs.size(); ++i) {
        if (runs[i].cls != kNode) {
          append_run(out, first, runs[i].begin, static_cast<std::uint8_t>(runs[i].cls));
          continue;
        }
        const std::int32_t a = runs[i].begin, b = runs[i + 1].begin;
        for (std::int32_t c = a / f; c <= (b - 1) / f; ++c) {
          const std::size_t cell = row + static_cast<std::size_t>(c);
          const std::uint8_t cls = refined_[cell] ? kNode : ((coarse_label_[cell] & 3) == 2 ? kUnseenOut : kUnseenIn);
          append_run(out, first, std::max(a, c * f), cls);
        }
      }
    });
  }

  // UNSEEN voxels on the source side become EMPTY.
  std::int64_t relabel(const FlowGrid& fine, const ClassLines& lines) {
    std::vector<std::int64_t> outside(static_cast<std::size_t>(dims_.z), 0);
    in_arena(opts_.threads, [&] {
      tbb::parallel_for(box_.z0, box_.z1 + 1, [&](int z) {
        std::vector<Element> line(static_cast<std::size_t>(dims_.x));
        std::int64_t n = 0;
        for (int y = box_.y0; y <= box_.y1; ++y) {
          const auto runs = lines.line(y, z);
          bool read = false;
          for (std::size_t i = 0; i + 1 < runs.size(); ++i) {
            const auto cls = static_cast<std::uint8_t>(runs[i].cls);
            if (cls != kUnseenOut && cls != kNode) continue;
            if (!read) {
              volume_.read_line(y, z, line);
              read = true;
            }
            for (std::int32_t x = runs[i].begin; x < runs[i + 1].begin; ++x) {
              if (cls == kNode && !fine.source_side(fine.slot(x, y, z))) continue;
              line[static_cast<std::size_t>(x)] = Element::empty();
              ++n;
            }
          }
          if (read) volume_.write_line(y, z, line);
        }
        outside[static_cast<std::size_t>(z)] = n;
      });
    });
    std::int64_t total = 0;
    for (const std::int64_t n : outside) total += n;
    return total;
  }

  Volume& volume_;
  const MinCutOptions& opts_;
  Dims dims_;
  Box box_;
  int factor_ = 1;
  Dims cdims_;
  ClassLines base_, fine_;                  // the classes, before and after the coarse cut
  std::vector<std::uint8_t> coarse_label_;  // per block, see solve_coarse
  std::vector<std::uint8_t> refined_;       // per block: solved exactly
};

}  // namespace

MinCutStats fill_mincut(volume::Volume& volume, const MinCutOptions& opts) {
  if (opts.box && opts.box->is_empty()) throw InputError("min-cut: the box is empty");
  if (opts.coarse_factor < 0 || opts.coarse_factor > 8)
    throw InputError("min-cut: coarse_factor " + std::to_string(opts.coarse_factor) + " not in [0, 8]");
  return VolumeCut(volume, opts).run();
}

}  // namespace holefill::fill
