// The max-flow solver behind the cut (fill/detail/flow_grid.h) against a
// plain Edmonds-Karp on an explicit graph of the same problem: random node
// sets across tile borders, face capacities up to the byte's limit both ways,
// terminal faces on either side; the flow's value and the source side
// (the nodes reachable from the source in the residual graph, the same for
// every maximum flow) must be equal, for every thread count.
#include <gtest/gtest.h>
#include <array>

#include <deque>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "fill/detail/flow_grid.h"

namespace holefill::fill::detail {
namespace {

struct Problem {
  Dims dims;
  std::vector<char> node;               // per cell, x fastest
  std::vector<std::array<int, 6>> cap;  // per cell and direction
  std::vector<int> to_source, to_sink;  // faces toward each terminal
  std::size_t index(int x, int y, int z) const { return (std::size_t(z) * dims.y + y) * dims.x + x; }
};

// Nodes with probability `density`; each face between two nodes gets
// capacities c and c' with c + c' <= kMaxFaceCapacity, a fifth of them at
// that limit.
Problem random_problem(Dims dims, double density, int max_terminal, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  Problem p{dims, std::vector<char>(dims.count()), std::vector<std::array<int, 6>>(dims.count()),
            std::vector<int>(dims.count()), std::vector<int>(dims.count())};
  for (auto& n : p.node) n = u(rng) < density;
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x) {
        const std::size_t i = p.index(x, y, z);
        if (!p.node[i]) continue;
        if (u(rng) < 0.3) p.to_source[i] = static_cast<int>(rng() % (max_terminal + 1));
        if (u(rng) < 0.3) p.to_sink[i] = static_cast<int>(rng() % (max_terminal + 1));
        for (int d = 0; d < 6; d += 2) {
          const int nx = x + kDx[d], ny = y + kDy[d], nz = z + kDz[d];
          if (nx >= dims.x || ny >= dims.y || nz >= dims.z || !p.node[p.index(nx, ny, nz)]) continue;
          const int forward = static_cast<int>(rng() % (kMaxFaceCapacity + 1));
          const int room = kMaxFaceCapacity - forward;
          const int backward = u(rng) < 0.2 ? room : static_cast<int>(rng() % (room + 1));
          p.cap[i][d] = forward;
          p.cap[p.index(nx, ny, nz)][d + 1] = backward;
        }
      }
  return p;
}

struct Answer {
  std::int64_t flow = 0;
  std::vector<char> source_side;  // per cell
};

Answer edmonds_karp(const Problem& p) {
  const std::size_t n = p.node.size(), source = n, sink = n + 1;
  std::vector<std::vector<std::pair<std::size_t, std::int64_t>>> adj(n + 2);  // (to, edge index)
  std::vector<std::int64_t> residual;
  std::vector<std::size_t> tail;  // per edge: where it starts; edges come in pairs (e, e ^ 1)
  auto add_edge = [&](std::size_t a, std::size_t b, std::int64_t c) {
    adj[a].push_back({b, static_cast<std::int64_t>(residual.size())});
    residual.push_back(c), tail.push_back(a);
    adj[b].push_back({a, static_cast<std::int64_t>(residual.size())});
    residual.push_back(0), tail.push_back(b);
  };
  for (int z = 0; z < p.dims.z; ++z)
    for (int y = 0; y < p.dims.y; ++y)
      for (int x = 0; x < p.dims.x; ++x) {
        const std::size_t i = p.index(x, y, z);
        if (!p.node[i]) continue;
        if (p.to_source[i]) add_edge(source, i, p.to_source[i]);
        if (p.to_sink[i]) add_edge(i, sink, p.to_sink[i]);
        for (int d = 0; d < 6; ++d) {
          const int nx = x + kDx[d], ny = y + kDy[d], nz = z + kDz[d];
          if (nx < 0 || ny < 0 || nz < 0 || nx >= p.dims.x || ny >= p.dims.y || nz >= p.dims.z) continue;
          if (p.cap[i][d]) add_edge(i, p.index(nx, ny, nz), p.cap[i][d]);
        }
      }
  Answer a;
  while (true) {
    std::vector<std::int64_t> via(n + 2, -1);  // edge into each reached vertex
    std::vector<char> reached(n + 2, 0);
    std::deque<std::size_t> queue{source};
    reached[source] = 1;
    while (!queue.empty() && !reached[sink]) {
      const std::size_t v = queue.front();
      queue.pop_front();
      for (const auto& [w, e] : adj[v])
        if (residual[static_cast<std::size_t>(e)] > 0 && !reached[w]) {
          reached[w] = 1;
          via[w] = e;
          queue.push_back(w);
        }
    }
    if (!reached[sink]) {
      a.source_side.assign(reached.begin(), reached.begin() + static_cast<std::ptrdiff_t>(n));
      return a;
    }
    std::int64_t f = std::numeric_limits<std::int64_t>::max();
    std::vector<std::int64_t> path;
    for (std::size_t v = sink; v != source;) {
      const std::int64_t e = via[v];
      path.push_back(e);
      f = std::min(f, residual[static_cast<std::size_t>(e)]);
      v = tail[static_cast<std::size_t>(e)];
    }
    for (const std::int64_t e : path) {
      residual[static_cast<std::size_t>(e)] -= f;
      residual[static_cast<std::size_t>(e ^ 1)] += f;
    }
    a.flow += f;
  }
}

Answer solve(const Problem& p, int threads, FlowGrid::Work* work = nullptr,
             std::size_t ibfs_levels = std::numeric_limits<std::size_t>::max()) {
  FlowGrid grid(p.dims);
  grid.limit_ibfs_levels(ibfs_levels);
  for (int z = 0; z < p.dims.z; ++z)
    for (int y = 0; y < p.dims.y; ++y)
      for (int x = 0; x < p.dims.x; ++x)
        if (p.node[p.index(x, y, z)]) grid.mark(x, y, z);
  grid.allocate();
  for (int z = 0; z < p.dims.z; ++z)
    for (int y = 0; y < p.dims.y; ++y)
      for (int x = 0; x < p.dims.x; ++x) {
        const std::size_t i = p.index(x, y, z);
        if (!p.node[i]) continue;
        const std::int32_t s = grid.slot(x, y, z);
        grid.make_node(s);
        grid.add_terminal(s, true, p.to_source[i]);
        grid.add_terminal(s, false, p.to_sink[i]);
        for (int d = 0; d < 6; ++d) {
          const int nx = x + kDx[d], ny = y + kDy[d], nz = z + kDz[d];
          if (nx < 0 || ny < 0 || nz < 0 || nx >= p.dims.x || ny >= p.dims.y || nz >= p.dims.z) continue;
          if (p.node[p.index(nx, ny, nz)]) grid.add_capacity(s, d, p.cap[i][d]);
        }
      }
  grid.finalize_terminals();
  Answer a;
  a.flow = grid.max_flow(threads, {});
  a.source_side.assign(p.node.size(), 0);
  for (int z = 0; z < p.dims.z; ++z)
    for (int y = 0; y < p.dims.y; ++y)
      for (int x = 0; x < p.dims.x; ++x)
        if (p.node[p.index(x, y, z)]) a.source_side[p.index(x, y, z)] = grid.source_side(grid.slot(x, y, z));
  if (work) *work = grid.work();
  return a;
}

void expect_same(const Answer& got, const Answer& want, const Problem& p, const std::string& what) {
  EXPECT_EQ(got.flow, want.flow) << what;
  for (std::size_t i = 0; i < p.node.size(); ++i)
    if (p.node[i]) {
      ASSERT_EQ(got.source_side[i], want.source_side[i]) << what << ", cell " << i;
    }
}

TEST(FlowGrid, EqualsEdmondsKarpOnRandomGrids) {
  // BK alone, IBFS stopped after 1 to 4 levels and finished by BK, and IBFS
  // whole; per way the augmentations, the orphans, and BK's share.
  constexpr std::size_t kWhole = std::numeric_limits<std::size_t>::max();
  const std::array<std::size_t, 6> ways{0, 1, 2, 4, 8, kWhole};
  std::array<FlowGrid::Work, ways.size()> total{};
  for (std::uint32_t seed = 1; seed <= 12; ++seed) {
    std::mt19937 rng(seed);
    // Sizes that are not multiples of the tile, so that nodes sit on tile borders.
    const Dims dims{5 + static_cast<int>(seed % 9), 6 + static_cast<int>(seed % 7), 7 + static_cast<int>(seed % 5)};
    const Problem p = random_problem(dims, 0.55 + 0.03 * (seed % 10), seed % 3 == 0 ? 300 : 12, rng);
    const Answer want = edmonds_karp(p);
    for (std::size_t w = 0; w < ways.size(); ++w) {
      const std::string what = "seed " + std::to_string(seed) + ", IBFS levels " + std::to_string(ways[w]);
      FlowGrid::Work work;
      expect_same(solve(p, 1, &work, ways[w]), want, p, what);
      total[w].augmentations += work.augmentations, total[w].orphans += work.orphans;
      total[w].bk_augmentations += work.bk_augmentations;
      for (const int threads : {2, 3})
        expect_same(solve(p, threads, nullptr, ways[w]), want, p, what + ", " + std::to_string(threads) + " threads");
    }
  }
  // Every way reached augmenting paths and orphans to adopt; BK alone made
  // every augmentation, BK after a cut-short IBFS some, after a whole IBFS
  // at most a few of the thousands.
  for (const FlowGrid::Work& sum : total) {
    EXPECT_GT(sum.augmentations, 1000);
    EXPECT_GT(sum.orphans, 100);
  }
  EXPECT_EQ(total[0].bk_augmentations, total[0].augmentations);
  EXPECT_GT(total[1].bk_augmentations, 100);
  EXPECT_LT(total.back().bk_augmentations * 100, total.back().augmentations);
}

// A face loaded past the byte's limit is refused, not wrapped.
TEST(FlowGrid, FaceCapacitiesBeyondTheLimitThrow) {
  const Dims dims{2, 1, 1};
  for (const auto& [forward, backward, refused] :
       std::vector<std::tuple<int, int, bool>>{{254, 0, false}, {200, 54, false}, {200, 55, true}, {250, 10, true}}) {
    FlowGrid grid(dims);
    grid.mark(0, 0, 0);
    grid.allocate();
    const std::int32_t a = grid.slot(0, 0, 0), b = grid.slot(1, 0, 0);
    grid.make_node(a), grid.make_node(b);
    grid.add_capacity(a, 0, forward / 2), grid.add_capacity(a, 0, forward - forward / 2);
    grid.add_capacity(b, 1, backward);
    if (refused) {
      EXPECT_THROW(grid.finalize_terminals(), std::length_error) << forward << " + " << backward;
    } else {
      EXPECT_NO_THROW(grid.finalize_terminals()) << forward << " + " << backward;
    }
  }
}

}  // namespace
}  // namespace holefill::fill::detail
