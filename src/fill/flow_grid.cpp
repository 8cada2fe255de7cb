// The Boykov-Kolmogorov solver of detail/flow_grid.h.
#include "fill/detail/flow_grid.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

#include <tbb/task_arena.h>

#include "core/parallel.h"

namespace holefill::fill::detail {
FlowGrid::FlowGrid(Dims dims) : dims_(dims) {
  tdims_ = {(dims.x + kTile - 1) >> kTileShift, (dims.y + kTile - 1) >> kTileShift, (dims.z + kTile - 1) >> kTileShift};
  tile_base_.assign(static_cast<std::size_t>(tdims_.count()), -1);
}

void FlowGrid::allocate() {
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

void FlowGrid::finalize_terminals() {
  for (std::size_t s = 0; s < rcap_.size(); ++s)
    for (int d = 0; d < 6; d += 2) {
      if (!(node_mask_[s] >> d & 1)) continue;
      const int both = rcap_[s][d] + rcap_[static_cast<std::size_t>(neighbour(static_cast<std::int32_t>(s), d))][d + 1];
      if (both > kMaxFaceCapacity)  // add_capacity saturates at 255, one more: an overflow shows
        throw std::length_error("min-cut: a face's capacities exceed " + std::to_string(kMaxFaceCapacity));
    }
  nodes_ = 0;
  for (std::size_t s = 0; s < tcap_.size(); ++s) {
    nodes_ += is_node_[s];
    if (ts_[s] > kMaxTerminal || dist_[s] > kMaxTerminal)
      throw std::length_error("min-cut: a node's terminal faces exceed " + std::to_string(kMaxTerminal));
    const auto a = static_cast<std::int32_t>(ts_[s]), b = static_cast<std::int32_t>(dist_[s]);
    constant_flow_ += std::min(a, b);
    tcap_[s] = static_cast<std::int16_t>(a - b);
    touches_[s] = static_cast<std::uint8_t>((a > 0 ? 1 : 0) | (b > 0 ? 2 : 0));
    ts_[s] = dist_[s] = 0;
  }
}

std::int64_t FlowGrid::max_flow(int threads, const std::function<void(double)>& report) {
  active_flag_.assign(rcap_.size(), 0);
  std::vector<std::int32_t> order;
  std::vector<std::size_t> first;
  components(order, first);
  const std::size_t count = first.size() - 1;
  std::vector<std::int64_t> flows(count, 0);
  std::vector<Work> work(count);  // per component, summed afterwards
  // Largest components first (components() orders them so).
  tbb::task_arena arena(arena_threads(threads));
  for_each_in_order(arena, count, [&](std::size_t c) {
    Search k;
    if (c == 0) k.report = report;  // the largest component stands for all
    solve_component(k, std::span(order).subspan(first[c], first[c + 1] - first[c]));
    flows[c] = k.flow;
    work[c] = {.augmentations = k.augmentations, .orphans = k.orphans_made, .bk_augmentations = k.bk_augmentations};
  });
  work_ = {};
  for (const Work& w : work)
    work_.augmentations += w.augmentations, work_.orphans += w.orphans, work_.bk_augmentations += w.bk_augmentations;
  std::int64_t flow = constant_flow_;
  for (const std::int64_t f : flows) flow += f;
  return flow;
}

void FlowGrid::components(std::vector<std::int32_t>& order, std::vector<std::size_t>& first) {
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

void FlowGrid::solve_component(Search& k, std::span<const std::int32_t> nodes) {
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
      if (tcap_[q] >= 0) continue;
      const int f = std::min({static_cast<int>(tcap_[s]), -static_cast<int>(tcap_[q]), static_cast<int>(rcap_[s][d])});
      tcap_[s] = static_cast<std::int16_t>(tcap_[s] - f);
      tcap_[q] = static_cast<std::int16_t>(tcap_[q] + f);
      rcap_[s][d] = static_cast<std::uint8_t>(rcap_[s][d] - f);
      rcap_[q][d ^ 1] = static_cast<std::uint8_t>(rcap_[q][d ^ 1] + f);
      k.flow += f;
    }
  }
  // IBFS finds the whole maximum flow on the statue, the dragon and the
  // bunny; then one search labels the source side. Where that search
  // reaches the sink, IBFS left a path (its adoption here is the paper's
  // without the lowering of its sons' labels) and BK augments the rest.
  if (ibfs_levels_ > 0) {
    max_flow_ibfs(k, nodes);
    if (label_source_side(k, nodes)) return;
  }
  const std::int64_t before_bk = k.augmentations;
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
      if (!tree_edge_open(p, d, q, tree)) continue;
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
    adopt(k);
    current = p;  // p may still have unexplored open edges
    if ((++iterations & 0xFFFF) == 0 && k.report) k.report(std::min(1.0, double(head) / double(k.active.size())));
  }
  k.bk_augmentations = k.augmentations - before_bk;
}

bool FlowGrid::label_source_side(Search& k, std::span<const std::int32_t> nodes) {
  std::vector<std::int32_t>& queue = k.active;
  queue.clear();
  for (const std::int32_t s : nodes)
    if (tcap_[s] > 0) {
      tree_[s] = kTreeS;
      queue.push_back(s);
    }
  bool closed = true;
  for (std::size_t head = 0; head < queue.size() && closed; ++head) {
    const std::int32_t u = queue[head];
    for (int d = 0; d < 6; ++d) {
      if (!(node_mask_[u] >> d & 1) || rcap_[u][d] == 0) continue;
      const std::int32_t q = neighbour(u, d);
      if (tree_[q] == kTreeS) continue;
      if (tcap_[q] < 0) closed = false;
      tree_[q] = kTreeS;
      queue.push_back(q);
    }
  }
  if (!closed)
    for (const std::int32_t u : queue) tree_[u] = kFree;
  queue.clear();
  return closed;
}

void FlowGrid::max_flow_ibfs(Search& k, std::span<const std::int32_t> nodes) {
  k.next_s.clear(), k.next_t.clear();
  for (const std::int32_t s : nodes) {
    if (tcap_[s] == 0) continue;
    tree_[s] = tcap_[s] > 0 ? kTreeS : kTreeT;
    parent_[s] = kTerminal;
    dist_[s] = 1;
    (tcap_[s] > 0 ? k.next_s : k.next_t).push_back(s);
    ++k.reached;
  }
  k.top_s = k.top_t = 1;
  // The trees grow in turn (growing the one with fewer orphans, as the
  // paper's code can, made no difference on the statue and the dragon).
  bool forward = true;
  std::size_t levels = 0;
  while (!k.next_s.empty() && !k.next_t.empty() && levels < ibfs_levels_) {
    grow_level(k, forward ? kTreeS : kTreeT);
    forward = !forward;
    // Progress: the share of the nodes the trees have reached (most of the
    // flow is found before they meet everywhere).
    if ((++levels & 7) == 0 && k.report) k.report(std::min(1.0, double(k.reached) / double(nodes.size())));
  }
  for (const std::int32_t s : nodes) {
    tree_[s] = kFree;
    parent_[s] = kOrphan;
    dist_[s] = 0;
  }
  k.next_s.clear(), k.next_t.clear(), k.orphans.clear();
}

void FlowGrid::grow_level(Search& k, std::uint8_t tree) {
  const bool s_tree = tree == kTreeS;
  std::vector<std::int32_t>& next = s_tree ? k.next_s : k.next_t;
  k.scanning.swap(next);
  next.clear();
  const std::uint32_t level = s_tree ? k.top_s++ : k.top_t++;
  for (std::size_t i = 0; i < k.scanning.size(); ++i) {
    const std::int32_t v = k.scanning[i];
    if (tree_[v] != tree || dist_[v] != level) continue;
    for (int d = 0; d < 6; ++d) {
      if (!(node_mask_[v] >> d & 1)) continue;
      const std::int32_t q = neighbour(v, d);
      if (s_tree ? rcap_[v][d] == 0 : rcap_[q][d ^ 1] == 0) continue;
      if (tree_[q] == kFree) {
        tree_[q] = tree;
        parent_[q] = static_cast<std::uint8_t>(d ^ 1);
        dist_[q] = level + 1;
        next.push_back(q);
        ++k.reached;
      } else if (tree_[q] != tree) {
        if (s_tree)
          augment(k, v, d, q);
        else
          augment(k, q, d ^ 1, v);
        adopt_by_level(k);
        if (tree_[v] != tree || dist_[v] != level) break;
        if (s_tree ? rcap_[v][d] > 0 : rcap_[q][d ^ 1] > 0) --d;  // the face may carry more
      }
    }
  }
  k.scanning.clear();
}

void FlowGrid::adopt_by_level(Search& k) {
  // Per tree, the labels that hold orphans now: lo .. hi.
  std::array<std::uint32_t, 2> lo{std::numeric_limits<std::uint32_t>::max(), std::numeric_limits<std::uint32_t>::max()};
  std::array<std::uint32_t, 2> hi{0, 0};
  const auto queue = [&](std::int32_t u, int t) {
    auto& buckets = k.buckets[t];
    if (buckets.size() <= dist_[u]) buckets.resize(dist_[u] + 1);
    buckets[dist_[u]].push_back(u);
    lo[t] = std::min(lo[t], dist_[u]);
    hi[t] = std::max(hi[t], dist_[u]);
  };
  for (const std::int32_t u : k.orphans) queue(u, tree_[u] == kTreeS ? 0 : 1);
  k.orphans.clear();
  for (const int t : {0, 1}) {
    const std::uint8_t tree = t == 0 ? kTreeS : kTreeT;
    auto& buckets = k.buckets[t];
    const std::uint32_t top = t == 0 ? k.top_s : k.top_t;
    // Children orphaned at label L land in bucket L + 1, so hi grows as the loop runs.
    for (std::uint32_t label = lo[t]; label <= hi[t]; ++label) {
      for (std::size_t i = 0; i < buckets[label].size(); ++i) {
        const std::int32_t v = buckets[label][i];
        // The lowest label among v's possible parents: in its tree, not
        // orphans, with an open face toward v; label - 1 ends the search.
        int best_d = -1;
        std::uint32_t best = std::numeric_limits<std::uint32_t>::max();
        for (int d = 0; d < 6 && best + 1 != label; ++d) {
          if (!(node_mask_[v] >> d & 1)) continue;
          const std::int32_t u = neighbour(v, d);
          if (tree_[u] != tree || parent_[u] == kOrphan || dist_[u] >= best) continue;
          if (tree == kTreeS ? rcap_[u][d ^ 1] == 0 : rcap_[v][d] == 0) continue;
          best = dist_[u];
          best_d = d;
        }
        if (best_d >= 0 && best + 1 == label) {
          parent_[v] = static_cast<std::uint8_t>(best_d);
          continue;
        }
        // Relabelled or freed: either way its children lose their parent.
        for (int d = 0; d < 6; ++d) {
          if (!(node_mask_[v] >> d & 1)) continue;
          const std::int32_t u = neighbour(v, d);
          if (tree_[u] != tree || parent_[u] != (d ^ 1)) continue;
          parent_[u] = kOrphan;
          ++k.orphans_made;
          queue(u, t);
        }
        if (best_d < 0 || best + 1 > top) {
          tree_[v] = kFree;
          --k.reached;
          continue;
        }
        parent_[v] = static_cast<std::uint8_t>(best_d);
        dist_[v] = best + 1;
        if (dist_[v] == top) (t == 0 ? k.next_s : k.next_t).push_back(v);
        attach_free_sons(k, v, tree);
      }
      buckets[label].clear();
    }
  }
}

void FlowGrid::attach_free_sons(Search& k, std::int32_t v, std::uint8_t tree) {
  const std::uint32_t top = tree == kTreeS ? k.top_s : k.top_t;
  k.sons.assign(1, v);
  while (!k.sons.empty()) {
    const std::int32_t u = k.sons.back();
    k.sons.pop_back();
    if (dist_[u] >= top) continue;
    for (int d = 0; d < 6; ++d) {
      if (!(node_mask_[u] >> d & 1)) continue;
      const std::int32_t w = neighbour(u, d);
      if (tree_[w] != kFree || (tree == kTreeS ? rcap_[u][d] == 0 : rcap_[w][d ^ 1] == 0)) continue;
      tree_[w] = tree;
      parent_[w] = static_cast<std::uint8_t>(d ^ 1);
      dist_[w] = dist_[u] + 1;
      ++k.reached;
      if (dist_[w] == top)
        (tree == kTreeS ? k.next_s : k.next_t).push_back(w);
      else
        k.sons.push_back(w);
    }
  }
}

void FlowGrid::augment(Search& k, std::int32_t a, int d, std::int32_t b) {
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
  ++k.augmentations;
}

void FlowGrid::adopt(Search& k) {
  // augment() makes the orphans along each half of the path from the
  // meeting point toward its terminal: those nearest the terminal go first,
  // so that the deeper ones can re-attach to them rather than be freed with
  // their subtrees (on the statue of docs/benchmarks.md, 10.3 M orphans
  // instead of 14.1 M; the flow, and so the cut, is the same).
  std::reverse(k.orphans.begin(), k.orphans.end());
  for (std::size_t i = 0; i < k.orphans.size(); ++i) {
    const std::int32_t p = k.orphans[i];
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
      if (tree_[q] != tree) continue;
      if (tree == kTreeS ? rcap_[q][d ^ 1] > 0 : rcap_[p][d] > 0) activate(k, q);
      if (parent_[q] != kTerminal && parent_[q] != kOrphan && parent_[q] == (d ^ 1)) make_orphan(k, q);
    }
    tree_[p] = kFree;
  }
  k.orphans.clear();
}

}  // namespace holefill::fill::detail
