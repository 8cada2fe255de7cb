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
#include <string>
#include <limits>
#include <vector>

#include "fill/fill.h"

namespace holefill::fill {
namespace {

using volume::Element;
using volume::State;
using volume::Volume;

constexpr int kTileShift = 2;                  // tiles of 4 cells a side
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
    rcap_.assign(slots, {0, 0, 0, 0, 0, 0});
    node_mask_.assign(slots, 0);
    tcap_.assign(slots, 0);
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
  // Faces toward the source and the sink. Both at once send min of the two
  // straight through: that flow is part of every cut.
  void set_terminals(std::int32_t s, int from_source, int to_sink) {
    constant_flow_ += std::min(from_source, to_sink);
    tcap_[s] = static_cast<std::int16_t>(from_source - to_sink);
  }

  // Step 4. Returns the value of the minimum cut.
  std::int64_t max_flow(const std::function<void(double)>& report) {
    report_ = report;
    max_flow_bk();
    return flow_ + constant_flow_;
  }
  bool source_side(std::int32_t s) const { return tree_[s] == kTreeS; }
  bool is_node(std::int32_t s) const { return is_node_[s] != 0; }

  std::int64_t nodes() const { return nodes_; }
  std::size_t bytes() const {
    return rcap_.size() * (sizeof(rcap_[0]) + sizeof(tcap_[0]) + 4 + 4 + 4) + tile_base_.size() * 4 +
           tiles_.size() * 8 + (active_.capacity() + orphans_.capacity()) * 4;
  }

 private:
  std::int64_t tile_of(int x, int y, int z) const {
    return (std::int64_t{z >> kTileShift} * tdims_.y + (y >> kTileShift)) * tdims_.x + (x >> kTileShift);
  }
  static int local_of(int x, int y, int z) {
    return ((z & (kTile - 1)) << (2 * kTileShift)) | ((y & (kTile - 1)) << kTileShift) | (x & (kTile - 1));
  }
  void coords_of(std::int32_t slot, int& x, int& y, int& z) const {
    const std::int64_t tile = tiles_[slot >> kSlotShift];
    const int local = slot & (kSlotsPerTile - 1);
    const int tx = static_cast<int>(tile % tdims_.x);
    const int ty = static_cast<int>((tile / tdims_.x) % tdims_.y);
    const int tz = static_cast<int>(tile / (std::int64_t{tdims_.x} * tdims_.y));
    x = (tx << kTileShift) | (local & (kTile - 1));
    y = (ty << kTileShift) | ((local >> kTileShift) & (kTile - 1));
    z = (tz << kTileShift) | (local >> (2 * kTileShift));
  }
  // The neighbour of node `slot` in direction d; only called where
  // node_mask_ says that neighbour is a node.
  std::int32_t neighbour(std::int32_t slot, int d) const {
    const int local = slot & (kSlotsPerTile - 1);
    const int shift = (d >> 1) * kTileShift;
    const int coord = (local >> shift) & (kTile - 1);
    const int step = (d & 1) ? -1 : 1;
    if (coord + step >= 0 && coord + step < kTile) return slot + step * (1 << shift);
    int x, y, z;
    coords_of(slot, x, y, z);
    return this->slot(x + kDx[d], y + kDy[d], z + kDz[d]);
  }

  // ---- Boykov-Kolmogorov ---------------------------------------------------
  // True if the edge from p toward its neighbour in direction d can carry
  // flow in the direction the tree of p grows (S: p -> q; T: q -> p).
  bool tree_edge_open(std::int32_t p, int d, std::int32_t q, std::uint8_t tree) const {
    return tree == kTreeS ? rcap_[p][d] > 0 : rcap_[q][d ^ 1] > 0;
  }

  void activate(std::int32_t s) {
    if (!active_flag_[s]) {
      active_flag_[s] = 1;
      active_.push_back(s);
    }
  }

  void max_flow_bk() {
    active_flag_.assign(rcap_.size(), 0);
    for (std::int32_t s = 0; s < static_cast<std::int32_t>(rcap_.size()); ++s) {
      if (!is_node_[s] || tcap_[s] == 0) continue;
      tree_[s] = tcap_[s] > 0 ? kTreeS : kTreeT;
      parent_[s] = kTerminal;
      dist_[s] = 1;
      activate(s);
    }
    std::size_t head = 0;
    std::int32_t current = -1;
    std::int64_t iterations = 0;
    while (true) {
      std::int32_t p = current;
      current = -1;
      if (p < 0 || tree_[p] == kFree) {
        p = -1;
        while (head < active_.size()) {
          const std::int32_t s = active_[head++];
          active_flag_[s] = 0;
          if (tree_[s] != kFree) {
            p = s;
            break;
          }
        }
        if (head > (1u << 20) && head * 2 > active_.size()) {
          active_.erase(active_.begin(), active_.begin() + static_cast<std::ptrdiff_t>(head));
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
        if (!tree_edge_open(p, d, q, tree)) continue;
        if (tree_[q] == kFree) {
          tree_[q] = tree;
          parent_[q] = static_cast<std::uint8_t>(d ^ 1);
          ts_[q] = ts_[p];
          dist_[q] = dist_[p] + 1;
          activate(q);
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
      ++time_;
      if (tree == kTreeS) {
        augment(p, meet_d, meet_q);
      } else {
        augment(meet_q, meet_d ^ 1, p);
      }
      adopt();
      current = p;  // p may still have unexplored open edges
      if ((++iterations & 0xFFFF) == 0 && report_) report_(std::min(1.0, double(head) / double(active_.size())));
    }
  }

  // Pushes the bottleneck along source -> ... -> a -(d)-> b -> ... -> sink.
  void augment(std::int32_t a, int d, std::int32_t b) {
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
      if (rcap_[pu][pd ^ 1] == 0) make_orphan(u);
      u = pu;
    }
    tcap_[u] = static_cast<std::int16_t>(tcap_[u] - f);
    if (tcap_[u] == 0) make_orphan(u);
    u = b;
    while (parent_[u] != kTerminal) {
      const int pd = parent_[u];
      const std::int32_t pu = neighbour(u, pd);
      rcap_[u][pd] = static_cast<std::uint8_t>(rcap_[u][pd] - f);
      rcap_[pu][pd ^ 1] = static_cast<std::uint8_t>(rcap_[pu][pd ^ 1] + f);
      if (rcap_[u][pd] == 0) make_orphan(u);
      u = pu;
    }
    tcap_[u] = static_cast<std::int16_t>(tcap_[u] + f);
    if (tcap_[u] == 0) make_orphan(u);
    flow_ += f;
  }

  void make_orphan(std::int32_t u) {
    parent_[u] = kOrphan;
    orphans_.push_back(u);
  }

  // Finds each orphan a new parent in its tree whose path to the terminal is
  // intact, or frees it (and orphans its children).
  void adopt() {
    for (std::size_t i = 0; i < orphans_.size(); ++i) {
      const std::int32_t p = orphans_[i];
      const std::uint8_t tree = tree_[p];
      int best_d = -1;
      std::uint32_t best_dist = std::numeric_limits<std::uint32_t>::max();
      for (int d = 0; d < 6; ++d) {
        if (!(node_mask_[p] >> d & 1)) continue;
        const std::int32_t q = neighbour(p, d);
        if (tree_[q] != tree) continue;
        // The edge q -> p (tree S) or p -> q (tree T) must be open.
        if (tree == kTreeS ? rcap_[q][d ^ 1] == 0 : rcap_[p][d] == 0) continue;
        std::uint32_t depth = 0;
        std::int32_t j = q;
        bool rooted = false;
        while (true) {
          if (ts_[j] == time_) {
            depth += dist_[j];
            rooted = true;
            break;
          }
          ++depth;
          if (parent_[j] == kTerminal) {
            ts_[j] = time_;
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
        for (j = q; ts_[j] != time_; j = neighbour(j, parent_[j])) {
          ts_[j] = time_;
          dist_[j] = depth--;
        }
      }
      if (best_d >= 0) {
        parent_[p] = static_cast<std::uint8_t>(best_d);
        ts_[p] = time_;
        dist_[p] = best_dist + 1;
        continue;
      }
      for (int d = 0; d < 6; ++d) {
        if (!(node_mask_[p] >> d & 1)) continue;
        const std::int32_t q = neighbour(p, d);
        if (tree_[q] != tree) continue;
        if (tree == kTreeS ? rcap_[q][d ^ 1] > 0 : rcap_[p][d] > 0) activate(q);
        if (parent_[q] != kTerminal && parent_[q] != kOrphan && parent_[q] == (d ^ 1)) make_orphan(q);
      }
      tree_[p] = kFree;
    }
    orphans_.clear();
  }

  Dims dims_, tdims_;
  std::vector<std::int32_t> tile_base_;  // per tile: first slot, or -1
  std::vector<std::int64_t> tiles_;      // allocated tiles, in slot order
  std::vector<std::array<std::uint8_t, 6>> rcap_;  // residual capacity toward each neighbour
  std::vector<std::uint8_t> node_mask_;  // bit d: the neighbour in direction d is a node
  std::vector<std::int16_t> tcap_;       // residual terminal capacity: > 0 source, < 0 sink
  std::vector<std::uint8_t> tree_, parent_, is_node_, active_flag_;
  std::vector<std::uint32_t> ts_, dist_;
  std::vector<std::int32_t> active_, orphans_;
  std::function<void(double)> report_;
  std::uint32_t time_ = 0;
  std::int64_t flow_ = 0, constant_flow_ = 0, nodes_ = 0;
};

// The cut problem of fill.h on a volume, exact or coarse to fine.
class VolumeCut {
 public:
  VolumeCut(Volume& volume, const MinCutOptions& opts)
      : volume_(volume), opts_(opts), dims_(volume.dims()) {
    box_ = opts.box ? intersect(*opts.box, Box::of(dims_)) : Box::of(dims_);
  }

  MinCutStats run() {
    MinCutStats stats;
    if (box_.is_empty()) return stats;
    stats.unseen = count_unseen();
    int f = opts_.coarse_factor;
    if (f == 0) f = stats.unseen > kExactLimit ? 4 : 1;
    stats.coarse_factor = f;
    if (f > 1) {
      factor_ = f;
      cdims_ = {(dims_.x + f - 1) / f, (dims_.y + f - 1) / f, (dims_.z + f - 1) / f};
      stats.coarse_nodes = solve_coarse(stats);
      choose_refined_blocks();
    }
    FlowGrid fine(dims_);
    auto rule = [&](int x, int y, int z) { return fine_rule(x, y, z); };
    for_each_unseen([&](int x, int y, int z) {
      if (rule(x, y, z) == kNode) fine.mark(x, y, z);
    });
    fine.allocate();
    build_fine(fine, rule);
    stats.nodes = fine.nodes();
    stats.graph_bytes = std::max(stats.graph_bytes, fine.bytes());
    stats.cut_faces = fine.max_flow([&](double t) { report(0.55 + 0.35 * t); });
    stats.graph_bytes = std::max(stats.graph_bytes, fine.bytes());
    stats.outside = relabel(fine);
    report(1.0);
    return stats;
  }

 private:
  void report(double fraction) const {
    if (opts_.progress) opts_.progress("min-cut", fraction);
  }

  static std::uint8_t classify(const Element& e) {
    switch (e.state) {
      case State::kEmpty: return kSource;
      case State::kSeen: return e.distance_q > 0 ? kSource : kSink;
      case State::kUnseen: return kNode;
    }
    return kSink;
  }

  // Calls fn(x, y, z) for every UNSEEN voxel in the box, z outer.
  template <class Fn>
  void for_each_unseen(Fn fn) const {
    std::vector<Element> line(static_cast<std::size_t>(dims_.x));
    for (int z = box_.z0; z <= box_.z1; ++z)
      for (int y = box_.y0; y <= box_.y1; ++y) {
        Element constant;
        if (volume_.line_is_constant(y, z, &constant)) {
          if (constant.state == State::kUnseen)
            for (int x = box_.x0; x <= box_.x1; ++x) fn(x, y, z);
          continue;
        }
        if (!(volume_.encoded_line(y, z).state_mask() & volume::state_bit(State::kUnseen))) continue;
        volume_.read_line(y, z, line);
        for (int x = box_.x0; x <= box_.x1; ++x)
          if (line[x].state == State::kUnseen) fn(x, y, z);
      }
  }

  std::int64_t count_unseen() const {
    std::int64_t n = 0;
    for_each_unseen([&](int, int, int) { ++n; });
    return n;
  }

  // Fills `out` (dims.x * dims.y) with the classes of slice z: kSource,
  // kSink, or for UNSEEN voxels in the box what `rule` says; UNSEEN voxels
  // outside the box are kSink, slices beyond the border kSource.
  template <class Rule>
  void classify_slice(int z, std::vector<std::uint8_t>& out, Rule rule) const {
    if (z < 0 || z >= dims_.z) {
      std::fill(out.begin(), out.end(), kSource);
      return;
    }
    std::vector<Element>& line = line_buffer_;
    line.resize(static_cast<std::size_t>(dims_.x));
    const bool z_in = z >= box_.z0 && z <= box_.z1;
    for (int y = 0; y < dims_.y; ++y) {
      std::uint8_t* row = out.data() + static_cast<std::size_t>(y) * dims_.x;
      const bool yz_in = z_in && y >= box_.y0 && y <= box_.y1;
      Element constant;
      if (volume_.line_is_constant(y, z, &constant)) {
        const std::uint8_t c = classify(constant);
        std::fill(row, row + dims_.x, c == kNode ? kSink : c);
        if (c == kNode && yz_in)
          for (int x = box_.x0; x <= box_.x1; ++x) row[x] = rule(x, y, z);
        continue;
      }
      volume_.read_line(y, z, line);
      for (int x = 0; x < dims_.x; ++x) {
        const std::uint8_t c = classify(line[x]);
        row[x] = c != kNode ? c : (yz_in && x >= box_.x0 && x <= box_.x1 ? rule(x, y, z) : kSink);
      }
    }
  }

  // Walks the box slice by slice with the classes of slices z-1, z, z+1 and
  // calls visit(x, y, z, neighbour_classes[6]) for every voxel of class
  // kNode (neighbours beyond the x/y border are kSource).
  template <class Rule, class Visit>
  void for_each_node_face(Rule rule, Visit visit, double p0, double p1) const {
    const std::size_t slice = static_cast<std::size_t>(dims_.x) * dims_.y;
    std::vector<std::uint8_t> cls[3];
    for (auto& c : cls) c.assign(slice, kSource);
    classify_slice(box_.z0 - 1, cls[0], rule);
    classify_slice(box_.z0, cls[1], rule);
    for (int z = box_.z0; z <= box_.z1; ++z) {
      classify_slice(z + 1, cls[2], rule);
      for (int y = box_.y0; y <= box_.y1; ++y) {
        const std::uint8_t* row = cls[1].data() + static_cast<std::size_t>(y) * dims_.x;
        for (int x = box_.x0; x <= box_.x1; ++x) {
          if (row[x] != kNode) continue;
          std::uint8_t n[6];
          for (int d = 0; d < 6; ++d) {
            const int nx = x + kDx[d], ny = y + kDy[d];
            if (nx < 0 || nx >= dims_.x || ny < 0 || ny >= dims_.y) {
              n[d] = kSource;
              continue;
            }
            const auto& plane = d == 4 ? cls[2] : (d == 5 ? cls[0] : cls[1]);
            n[d] = plane[static_cast<std::size_t>(ny) * dims_.x + nx];
          }
          visit(x, y, z, n);
        }
      }
      std::swap(cls[0], cls[1]);
      std::swap(cls[1], cls[2]);
      report(p0 + (p1 - p0) * (z - box_.z0 + 1) / (box_.z1 - box_.z0 + 1));
    }
  }

  template <class Rule>
  void build_fine(FlowGrid& grid, Rule rule) {
    for_each_node_face(
        rule,
        [&](int x, int y, int z, const std::uint8_t* n) {
          const std::int32_t s = grid.slot(x, y, z);
          grid.make_node(s);
          int from_source = 0, to_sink = 0;
          for (int d = 0; d < 6; ++d) {
            if (n[d] == kNode) grid.add_capacity(s, d, 1);
            else if (n[d] == kSource) ++from_source;
            else ++to_sink;
          }
          grid.set_terminals(s, from_source, to_sink);
        },
        0.4, 0.55);
  }

  // ---- coarse to fine ----------------------------------------------------
  std::size_t cell_of(int x, int y, int z) const {
    return (static_cast<std::size_t>(z / factor_) * cdims_.y + y / factor_) * cdims_.x + x / factor_;
  }

  // Solves the problem with the UNSEEN voxels of each block as one node
  // (capacities: the fine faces between them); records per block its label
  // and whether it touches the source and the sink.
  std::int64_t solve_coarse(MinCutStats& stats) {
    FlowGrid coarse(cdims_);
    const int f = factor_;
    for_each_unseen([&](int x, int y, int z) { coarse.mark(x / f, y / f, z / f); });
    coarse.allocate();
    const std::size_t cells = static_cast<std::size_t>(cdims_.count());
    std::vector<std::int32_t> from_source(cells, 0), to_sink(cells, 0);
    for_each_node_face(
        [](int, int, int) { return kNode; },
        [&](int x, int y, int z, const std::uint8_t* n) {
          const std::int32_t s = coarse.slot(x / f, y / f, z / f);
          coarse.make_node(s);
          const std::size_t cell = cell_of(x, y, z);
          for (int d = 0; d < 6; ++d) {
            if (n[d] == kNode) {
              // Faces inside a block tie voxels together; between blocks
              // they are the coarse capacities.
              if (cell_of(x + kDx[d], y + kDy[d], z + kDz[d]) != cell) coarse.add_capacity(s, d, 1);
            } else if (n[d] == kSource) {
              ++from_source[cell];
            } else {
              ++to_sink[cell];
            }
          }
        },
        0.0, 0.15);
    for (std::size_t cell = 0; cell < cells; ++cell) {
      if (!from_source[cell] && !to_sink[cell]) continue;
      const int cz = static_cast<int>(cell / (static_cast<std::size_t>(cdims_.x) * cdims_.y));
      const int cy = static_cast<int>((cell / cdims_.x) % cdims_.y);
      const int cx = static_cast<int>(cell % cdims_.x);
      coarse.set_terminals(coarse.slot(cx, cy, cz), from_source[cell], to_sink[cell]);
    }
    coarse.max_flow([&](double t) { report(0.15 + 0.15 * t); });
    stats.graph_bytes = coarse.bytes() + cells * 8;
    // 0 no UNSEEN, 1 inside, 2 outside; bit 2: touches the source, bit 3: the sink.
    coarse_label_.assign(cells, 0);
    for (int cz = 0; cz < cdims_.z; ++cz)
      for (int cy = 0; cy < cdims_.y; ++cy)
        for (int cx = 0; cx < cdims_.x; ++cx) {
          if (!coarse.has_tile(cx, cy, cz)) continue;
          const std::int32_t s = coarse.slot(cx, cy, cz);
          const std::size_t cell = (static_cast<std::size_t>(cz) * cdims_.y + cy) * cdims_.x + cx;
          if (!coarse.is_node(s)) continue;
          std::uint8_t label = coarse.source_side(s) ? 2 : 1;
          if (from_source[cell]) label |= 4;
          if (to_sink[cell]) label |= 8;
          coarse_label_[cell] = label;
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
          bool refine = (touches_source && touches_sink) || (side == 2 && touches_sink) ||
                        (side == 1 && touches_source);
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

  // The class of an UNSEEN voxel in the box at the fine level.
  std::uint8_t fine_rule(int x, int y, int z) const {
    if (factor_ == 1) return kNode;
    const std::size_t cell = cell_of(x, y, z);
    if (refined_[cell]) return kNode;
    return (coarse_label_[cell] & 3) == 2 ? kSource : kSink;
  }

  // UNSEEN voxels on the source side become EMPTY.
  std::int64_t relabel(const FlowGrid& fine) {
    std::int64_t outside = 0;
    std::vector<Element> line(static_cast<std::size_t>(dims_.x));
    for (int z = box_.z0; z <= box_.z1; ++z) {
      for (int y = box_.y0; y <= box_.y1; ++y) {
        Element constant;
        const bool is_constant = volume_.line_is_constant(y, z, &constant);
        if (is_constant ? constant.state != State::kUnseen
                        : !(volume_.encoded_line(y, z).state_mask() & volume::state_bit(State::kUnseen)))
          continue;
        volume_.read_line(y, z, line);
        bool changed = false;
        for (int x = box_.x0; x <= box_.x1; ++x) {
          if (line[x].state != State::kUnseen) continue;
          const std::uint8_t c = fine_rule(x, y, z);
          const bool is_outside = c == kNode ? fine.source_side(fine.slot(x, y, z)) : c == kSource;
          if (is_outside) {
            line[x] = Element::empty();
            changed = true;
            ++outside;
          }
        }
        if (changed) volume_.write_line(y, z, line);
      }
      report(0.9 + 0.1 * (z - box_.z0 + 1) / (box_.z1 - box_.z0 + 1));
    }
    return outside;
  }

  Volume& volume_;
  const MinCutOptions& opts_;
  Dims dims_;
  Box box_;
  int factor_ = 1;
  Dims cdims_;
  std::vector<std::uint8_t> coarse_label_;  // per block, see solve_coarse
  std::vector<std::uint8_t> refined_;       // per block: solved exactly
  mutable std::vector<Element> line_buffer_;
};

}  // namespace

MinCutStats fill_mincut(volume::Volume& volume, const MinCutOptions& opts) {
  if (opts.box && opts.box->is_empty()) throw InputError("min-cut: the box is empty");
  if (opts.coarse_factor < 0 || opts.coarse_factor > 8)
    throw InputError("min-cut: coarse_factor " + std::to_string(opts.coarse_factor) + " not in [0, 8]");
  return VolumeCut(volume, opts).run();
}

}  // namespace holefill::fill
