#pragma once
// The maximum-flow solver behind the minimum cut (fill.h's fill_mincut) on
// an implicit 6-connected grid of cells: incremental breadth-first search
// (IBFS: Goldberg, Hed, Kaplan, Tarjan & Werneck, "Maximum Flows by
// Incremental Breadth-First Search", ESA 2011), then Boykov-Kolmogorov
// augmenting paths (Boykov & Kolmogorov, "An Experimental Comparison of
// Min-Cut/Max-Flow Algorithms for Energy Minimization in Vision", PAMI
// 2004) from IBFS's flow for any path IBFS left.
//
// A node costs 21 bytes (Boost.Graph's explicit adjacency list costs about
// 200): nodes live in 4x4x4 tiles, only tiles holding a node are allocated,
// a neighbour's slot is computed from the tile table instead of stored, and
// a face's residual capacities fit in a byte each way.
//
// Use: mark the tiles that hold nodes (mark), allocate, give the nodes
// their faces (make_node, add_capacity, add_terminal), finalize_terminals,
// then max_flow. Afterwards source_side(s) is true exactly for the nodes
// reachable from the source in the residual graph: the same set for every
// maximum flow, so for every thread count and either algorithm.
#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <vector>

#include "core/core.h"

namespace holefill::fill::detail {

constexpr int kTileShift = 2;  // tiles of 4 cells a side
constexpr int kTile = 1 << kTileShift;
constexpr int kSlotsPerTile = kTile * kTile * kTile;
constexpr int kSlotShift = 3 * kTileShift;

// The most a face may carry, both directions together (a byte a direction,
// which holds the reverse residual too; 255 marks an overflow), and the
// most faces a node may have toward either terminal (tcap_ is an int16).
constexpr int kMaxFaceCapacity = 254;
constexpr int kMaxTerminal = 32767;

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

// A maximum-flow problem on a 3-D grid of cells, 6-connected. Cells that
// are nodes live in allocated 4x4x4 tiles; every other cell is not part of
// the graph (its faces are folded into the terminal capacities).
class FlowGrid {
 public:
  explicit FlowGrid(Dims dims);

  // Step 1: mark the tiles that hold nodes (tile_base_ holds 0 for marked).
  void mark(int x, int y, int z) { tile_base_[tile_of(x, y, z)] = 0; }

  // Step 2: give every marked tile its 64 slots.
  void allocate();

  // Step 3: nodes and capacities. The neighbour in direction d of a node
  // given capacity must be a node too.
  std::int32_t slot(int x, int y, int z) const { return tile_base_[tile_of(x, y, z)] + local_of(x, y, z); }
  bool has_tile(int x, int y, int z) const { return tile_base_[tile_of(x, y, z)] >= 0; }
  void make_node(std::int32_t s) { is_node_[s] = 1; }
  // Adds cap to the face of s toward direction d. The two directions of a
  // face may hold at most kMaxFaceCapacity together (the reverse residual
  // of a face is stored in the same byte width); finalize_terminals checks.
  void add_capacity(std::int32_t s, int d, int cap) {
    rcap_[s][d] = static_cast<std::uint8_t>(std::min(rcap_[s][d] + cap, 255));
    node_mask_[s] |= static_cast<std::uint8_t>(1u << d);
  }
  // Faces toward the source and the sink, n at a time (step 3 too). Until
  // finalize_terminals the counts live in ts_ and dist_, which the flow
  // only needs afterwards: that saves 8 bytes a slot at the peak.
  void add_terminal(std::int32_t s, bool source, int n) { (source ? ts_ : dist_)[s] += static_cast<std::uint32_t>(n); }
  // Step 3b: the terminal capacities. A node with faces toward both sends
  // the smaller count straight through: that flow is part of every cut.
  // Throws std::length_error if a face's two directions hold more than
  // kMaxFaceCapacity or a node's terminal count exceeds kMaxTerminal.
  void finalize_terminals();
  bool touches_source(std::int32_t s) const { return touches_[s] & 1; }
  bool touches_sink(std::int32_t s) const { return touches_[s] & 2; }

  // Step 4. Returns the value of the minimum cut. The connected components
  // of the graph are independent problems, solved on `threads` threads
  // (0 = all cores); the result does not depend on the count.
  std::int64_t max_flow(int threads, const std::function<void(double)>& report);
  // What the last max_flow did (for tests: that a case reached a path).
  struct Work {
    std::int64_t augmentations = 0, orphans = 0;
    std::int64_t bk_augmentations = 0;  // of the augmentations, those BK made after IBFS
  };
  // Tests only: IBFS grows at most this many levels (0: BK alone), so that
  // BK finishes a flow IBFS left unfinished.
  void limit_ibfs_levels(std::size_t levels) { ibfs_levels_ = levels; }
  const Work& work() const { return work_; }
  bool source_side(std::int32_t s) const { return tree_[s] == kTreeS; }
  bool is_node(std::int32_t s) const { return is_node_[s] != 0; }

  std::int64_t nodes() const { return nodes_; }  // counted by finalize_terminals
  // Bytes held by the graph now.
  std::size_t bytes() const {
    auto held = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
    return held(tile_base_) + held(tiles_) + held(neighbour_tile_) + held(rcap_) + held(node_mask_) + held(tcap_) +
           held(touches_) + held(tree_) + held(parent_) + held(is_node_) + held(active_flag_) + held(ts_) + held(dist_);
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
    // IBFS: each tree's next level (its nodes labelled top_s, top_t), and
    // the orphans by tree and label.
    std::vector<std::int32_t> next_s, next_t, scanning, sons;
    std::uint32_t top_s = 1, top_t = 1;
    std::int64_t reached = 0;  // nodes in either tree
    std::array<std::vector<std::vector<std::int32_t>>, 2> buckets;
    std::uint32_t time = 0;
    std::int64_t flow = 0, augmentations = 0, orphans_made = 0, bk_augmentations = 0;
    std::function<void(double)> report;
  };

  // The nodes grouped by connected component (each group in slot order),
  // largest component first; first[c] .. first[c + 1] is component c.
  void components(std::vector<std::int32_t>& order, std::vector<std::size_t>& first);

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

  // Solves the component whose nodes (in slot order) are `nodes`: IBFS,
  // then one search that labels the source side (tree_, as source_side
  // reads it), or, where IBFS left a path, BK from IBFS's flow, whose trees
  // then label it.
  void solve_component(Search& k, std::span<const std::int32_t> nodes);

  // Incremental breadth-first search (Goldberg, Hed, Kaplan, Tarjan and
  // Werneck, "Maximum Flows by Incremental Breadth-First Search", ESA
  // 2011): the two trees grow a level at a time and keep every node's
  // label (dist_) its depth, so an orphan finds a parent one level up or
  // is relabelled instead of freeing its subtree, as BK does. Leaves a
  // flow and resets the trees for BK.
  void max_flow_ibfs(Search& k, std::span<const std::int32_t> nodes);
  // Labels the source side (tree_ kTreeS) by a search from the source over
  // the residual graph and returns true, or, where the search reaches a
  // node with sink excess (a path left to augment), leaves tree_ as it
  // found it and returns false.
  bool label_source_side(Search& k, std::span<const std::int32_t> nodes);
  // Scans one level of `tree`: its free neighbours join the next level,
  // a neighbour in the other tree closes a path to augment.
  void grow_level(Search& k, std::uint8_t tree);
  // Re-attaches or relabels the orphans of the last augmentation, lowest
  // label first.
  void adopt_by_level(Search& k);
  // A relabelled node's free neighbours join its tree under it.
  void attach_free_sons(Search& k, std::int32_t v, std::uint8_t tree);

  // Pushes the bottleneck along source -> ... -> a -(d)-> b -> ... -> sink.
  void augment(Search& k, std::int32_t a, int d, std::int32_t b);

  void make_orphan(Search& k, std::int32_t u) {
    parent_[u] = kOrphan;
    k.orphans.push_back(u);
    ++k.orphans_made;
  }

  // Finds each orphan a new parent in its tree whose path to the terminal is
  // intact, or frees it (and orphans its children).
  void adopt(Search& k);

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
  std::int64_t constant_flow_ = 0, nodes_ = 0;
  std::size_t ibfs_levels_ = std::numeric_limits<std::size_t>::max();
  Work work_;
};

}  // namespace holefill::fill::detail
