// Minimum s-t cut labelling of UNSEEN voxels (see fill.h), solved with the
// Boykov-Kolmogorov augmenting-path algorithm (Boykov & Kolmogorov, "An
// Experimental Comparison of Min-Cut/Max-Flow Algorithms for Energy
// Minimization in Vision", PAMI 2004) on an implicit 6-connected grid.
//
// Why not Boost.Graph's boykov_kolmogorov_max_flow: with an explicit
// adjacency list it costs about 200 bytes per node; the bunny at 0.5 mm has
// ~10 M UNSEEN voxels. Here a node costs 17 bytes: nodes live in 4x4x4
// blocks (only blocks holding a node are allocated), so a neighbour's index
// is computed from the block table instead of stored, and unit face
// capacities fit in a byte.
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "fill/fill.h"

namespace holefill::fill {
namespace {

using volume::Element;
using volume::State;
using volume::Volume;

constexpr int kBlockShift = 2;                 // blocks of 4 voxels a side
constexpr int kBlock = 1 << kBlockShift;
constexpr int kSlotsPerBlock = kBlock * kBlock * kBlock;
constexpr int kSlotShift = 3 * kBlockShift;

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

std::uint8_t classify(const Element& e, bool in_box) {
  switch (e.state) {
    case State::kEmpty: return kSource;
    case State::kSeen: return e.distance_q > 0 ? kSource : kSink;
    case State::kUnseen: return in_box ? kNode : kSink;
  }
  return kSink;
}

class GridMinCut {
 public:
  GridMinCut(Volume& volume, const MinCutOptions& opts) : volume_(volume), opts_(opts) {
    dims_ = volume.dims();
    box_ = opts.box ? intersect(*opts.box, Box::of(dims_)) : Box::of(dims_);
    bdims_ = {(dims_.x + kBlock - 1) >> kBlockShift, (dims_.y + kBlock - 1) >> kBlockShift,
              (dims_.z + kBlock - 1) >> kBlockShift};
  }

  MinCutStats run() {
    MinCutStats stats;
    if (box_.is_empty()) return stats;
    allocate_blocks();
    build();
    stats.nodes = node_count_;
    stats.graph_bytes = graph_bytes();
    max_flow();
    stats.cut_faces = flow_ + constant_flow_;
    stats.outside = relabel();
    report(1.0);
    return stats;
  }

 private:
  // ---- layout ------------------------------------------------------------
  std::int64_t block_of(int x, int y, int z) const {
    return (std::int64_t{z >> kBlockShift} * bdims_.y + (y >> kBlockShift)) * bdims_.x + (x >> kBlockShift);
  }
  static int local_of(int x, int y, int z) {
    return ((z & (kBlock - 1)) << (2 * kBlockShift)) | ((y & (kBlock - 1)) << kBlockShift) | (x & (kBlock - 1));
  }
  std::int32_t slot_of(int x, int y, int z) const {
    return block_base_[block_of(x, y, z)] + local_of(x, y, z);
  }
  void coords_of(std::int32_t slot, int& x, int& y, int& z) const {
    const std::int64_t block = blocks_[slot >> kSlotShift];
    const int local = slot & (kSlotsPerBlock - 1);
    const int bx = static_cast<int>(block % bdims_.x);
    const int by = static_cast<int>((block / bdims_.x) % bdims_.y);
    const int bz = static_cast<int>(block / (std::int64_t{bdims_.x} * bdims_.y));
    x = (bx << kBlockShift) | (local & (kBlock - 1));
    y = (by << kBlockShift) | ((local >> kBlockShift) & (kBlock - 1));
    z = (bz << kBlockShift) | (local >> (2 * kBlockShift));
  }
  // The neighbour of node `slot` in direction d; only called where
  // node_mask_ says that neighbour is a node.
  std::int32_t neighbour(std::int32_t slot, int d) const {
    const int local = slot & (kSlotsPerBlock - 1);
    const int axis = d >> 1;
    const int shift = axis * kBlockShift;
    const int coord = (local >> shift) & (kBlock - 1);
    const int step = (d & 1) ? -1 : 1;
    if (coord + step >= 0 && coord + step < kBlock) return slot + step * (1 << shift);
    int x, y, z;
    coords_of(slot, x, y, z);
    return slot_of(x + kDx[d], y + kDy[d], z + kDz[d]);
  }

  void report(double fraction) const {
    if (opts_.progress) opts_.progress("min-cut", fraction);
  }

  // Marks every block holding a node and gives it 64 slots.
  void allocate_blocks() {
    const std::int64_t block_count = std::int64_t{bdims_.x} * bdims_.y * bdims_.z;
    block_base_.assign(static_cast<std::size_t>(block_count), -1);
    std::vector<Element> line(static_cast<std::size_t>(dims_.x));
    std::vector<char> used(static_cast<std::size_t>(block_count), 0);
    for (int z = box_.z0; z <= box_.z1; ++z) {
      for (int y = box_.y0; y <= box_.y1; ++y) {
        Element constant;
        if (volume_.line_is_constant(y, z, &constant)) {
          if (constant.state != State::kUnseen) continue;
          for (int x = box_.x0; x <= box_.x1; x += kBlock) used[block_of(x, y, z)] = 1;
          used[block_of(box_.x1, y, z)] = 1;
          continue;
        }
        volume_.read_line(y, z, line);
        for (int x = box_.x0; x <= box_.x1; ++x)
          if (line[x].state == State::kUnseen) used[block_of(x, y, z)] = 1;
      }
    }
    for (std::int64_t b = 0; b < block_count; ++b) {
      if (!used[b]) continue;
      if (blocks_.size() >= static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() >> kSlotShift))
        throw InputError("min-cut: volume too large for one graph; limit it with a box");
      block_base_[b] = static_cast<std::int32_t>(blocks_.size() << kSlotShift);
      blocks_.push_back(b);
    }
    const std::size_t slots = blocks_.size() << kSlotShift;
    rcap_.assign(slots, {0, 0, 0, 0, 0, 0});
    node_mask_.assign(slots, 0);
    tcap_.assign(slots, 0);
    tree_.assign(slots, kFree);
    parent_.assign(slots, kOrphan);
    ts_.assign(slots, 0);
    dist_.assign(slots, 0);
    is_node_.assign(slots, 0);
  }

  // Classifies three slices at a time and sets capacities: one per voxel
  // face, faces to terminals folded into tcap_ (positive = from the source).
  void build() {
    const std::size_t slice = static_cast<std::size_t>(dims_.x) * dims_.y;
    std::vector<std::uint8_t> cls[3];
    for (auto& c : cls) c.assign(slice, kSource);
    std::vector<Element> line(static_cast<std::size_t>(dims_.x));
    auto load = [&](int z, std::vector<std::uint8_t>& out) {
      if (z < 0 || z >= dims_.z) {
        std::fill(out.begin(), out.end(), kSource);  // beyond the border: outside
        return;
      }
      const bool z_in = z >= box_.z0 && z <= box_.z1;
      for (int y = 0; y < dims_.y; ++y) {
        std::uint8_t* row = out.data() + static_cast<std::size_t>(y) * dims_.x;
        const bool yz_in = z_in && y >= box_.y0 && y <= box_.y1;
        Element constant;
        if (volume_.line_is_constant(y, z, &constant)) {
          const std::uint8_t outside_box = classify(constant, false);
          std::fill(row, row + dims_.x, outside_box);
          if (yz_in) std::fill(row + box_.x0, row + box_.x1 + 1, classify(constant, true));
          continue;
        }
        volume_.read_line(y, z, line);
        for (int x = 0; x < dims_.x; ++x) row[x] = classify(line[x], yz_in && x >= box_.x0 && x <= box_.x1);
      }
    };
    load(box_.z0 - 1, cls[0]);
    load(box_.z0, cls[1]);
    for (int z = box_.z0; z <= box_.z1; ++z) {
      load(z + 1, cls[2]);
      for (int y = box_.y0; y <= box_.y1; ++y) {
        const std::uint8_t* row = cls[1].data() + static_cast<std::size_t>(y) * dims_.x;
        for (int x = box_.x0; x <= box_.x1; ++x) {
          if (row[x] != kNode) continue;
          const std::int32_t s = slot_of(x, y, z);
          is_node_[s] = 1;
          ++node_count_;
          int from_source = 0, to_sink = 0;
          for (int d = 0; d < 6; ++d) {
            const int nx = x + kDx[d], ny = y + kDy[d];
            std::uint8_t c;
            if (nx < 0 || nx >= dims_.x || ny < 0 || ny >= dims_.y) {
              c = kSource;
            } else {
              const auto& plane = d == 4 ? cls[2] : (d == 5 ? cls[0] : cls[1]);
              c = plane[static_cast<std::size_t>(ny) * dims_.x + nx];
            }
            if (c == kNode) {
              rcap_[s][d] = 1;
              node_mask_[s] |= static_cast<std::uint8_t>(1u << d);
            } else if (c == kSource) {
              ++from_source;
            } else {
              ++to_sink;
            }
          }
          // A node tied to both terminals sends min of the two straight
          // through: that flow is part of every cut.
          constant_flow_ += std::min(from_source, to_sink);
          tcap_[s] = static_cast<std::int8_t>(from_source - to_sink);
        }
      }
      std::swap(cls[0], cls[1]);
      std::swap(cls[1], cls[2]);
      report(0.3 * (z - box_.z0 + 1) / (box_.z1 - box_.z0 + 1));
    }
  }

  std::size_t graph_bytes() const {
    const std::size_t slots = rcap_.size();
    return slots * (sizeof(rcap_[0]) + 1 + 1 + 1 + 1 + 4 + 4 + 1) + block_base_.size() * 4 + blocks_.size() * 8;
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

  void max_flow() {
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
      if ((++iterations & 0xFFFF) == 0) report(0.3 + 0.6 * std::min(1.0, double(head) / double(active_.size())));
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
    tcap_[u] = static_cast<std::int8_t>(tcap_[u] - f);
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
    tcap_[u] = static_cast<std::int8_t>(tcap_[u] + f);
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

  // Nodes in the S tree are reachable from the source in the residual
  // graph: they are outside and become EMPTY.
  std::int64_t relabel() {
    std::int64_t outside = 0;
    std::vector<Element> line(static_cast<std::size_t>(dims_.x));
    for (int z = box_.z0; z <= box_.z1; ++z) {
      for (int y = box_.y0; y <= box_.y1; ++y) {
        bool has_block = false;
        for (int x = box_.x0; x <= box_.x1 && !has_block; x += kBlock) has_block = block_base_[block_of(x, y, z)] >= 0;
        has_block = has_block || block_base_[block_of(box_.x1, y, z)] >= 0;
        if (!has_block) continue;
        bool changed = false;
        volume_.read_line(y, z, line);
        for (int x = box_.x0; x <= box_.x1; ++x) {
          if (line[x].state != State::kUnseen) continue;
          const std::int32_t s = slot_of(x, y, z);
          if (tree_[s] == kTreeS) {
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
  Dims bdims_;
  std::vector<std::int32_t> block_base_;  // per block: first slot, or -1
  std::vector<std::int64_t> blocks_;      // allocated blocks, in slot order
  std::vector<std::array<std::uint8_t, 6>> rcap_;  // residual capacity toward each neighbour
  std::vector<std::uint8_t> node_mask_;   // bit d: the neighbour in direction d is a node
  std::vector<std::int8_t> tcap_;         // residual terminal capacity: > 0 source, < 0 sink
  std::vector<std::uint8_t> tree_, parent_, is_node_, active_flag_;
  std::vector<std::uint32_t> ts_, dist_;
  std::vector<std::int32_t> active_, orphans_;
  std::uint32_t time_ = 0;
  std::int64_t flow_ = 0, constant_flow_ = 0, node_count_ = 0;
};

}  // namespace

MinCutStats fill_mincut(volume::Volume& volume, const MinCutOptions& opts) {
  if (opts.box && opts.box->is_empty()) throw InputError("min-cut: the box is empty");
  return GridMinCut(volume, opts).run();
}

}  // namespace holefill::fill
