// fill_mincut against a plain Edmonds-Karp max-flow on an explicit graph of
// the same cut problem, on small random volumes: the outside set must be the
// same voxel for voxel (the set reachable from the source in the residual
// graph is the same for every maximum flow), and so must the cut value.
#include <gtest/gtest.h>

#include <deque>
#include <map>
#include <random>

#include "fill/fill.h"

namespace holefill::fill {
namespace {

using volume::Element;
using volume::State;
using volume::Volume;

struct Reference {
  std::vector<char> outside;  // per voxel, x fastest
  std::int64_t cut = 0;
};

// The cut problem of fill.h, solved by breadth-first augmenting paths.
Reference reference_cut(const std::vector<Element>& voxels, Dims dims, Box box) {
  const std::int64_t n = dims.count();
  auto index = [&](int x, int y, int z) { return (std::int64_t{z} * dims.y + y) * dims.x + x; };
  std::vector<std::int64_t> node(n, -1);
  std::int64_t nodes = 0;
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x)
        if (voxels[index(x, y, z)].state == State::kUnseen && box.contains(x, y, z)) node[index(x, y, z)] = nodes++;
  const std::int64_t source = nodes, sink = nodes + 1;
  std::vector<std::map<std::int64_t, int>> cap(nodes + 2);
  const int dx[6] = {1, -1, 0, 0, 0, 0}, dy[6] = {0, 0, 1, -1, 0, 0}, dz[6] = {0, 0, 0, 0, 1, -1};
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x) {
        const std::int64_t u = node[index(x, y, z)];
        if (u < 0) continue;
        for (int d = 0; d < 6; ++d) {
          const int nx = x + dx[d], ny = y + dy[d], nz = z + dz[d];
          std::int64_t v;
          if (nx < 0 || ny < 0 || nz < 0 || nx >= dims.x || ny >= dims.y || nz >= dims.z) {
            v = source;
          } else if (node[index(nx, ny, nz)] >= 0) {
            v = node[index(nx, ny, nz)];
          } else {
            const Element& e = voxels[index(nx, ny, nz)];
            const bool outside = e.state == State::kEmpty || (e.state == State::kSeen && e.distance_q > 0);
            v = outside ? source : sink;
          }
          // Unit capacity on every face, both ways between two nodes (each
          // direction is set from its own side).
          if (v == source)
            cap[source][u] += 1;
          else if (v == sink)
            cap[u][sink] += 1;
          else
            cap[u][v] = 1;
        }
      }
  Reference ref;
  while (true) {
    std::vector<std::int64_t> prev(nodes + 2, -2);
    std::deque<std::int64_t> queue{source};
    prev[source] = -1;
    while (!queue.empty() && prev[sink] == -2) {
      const std::int64_t u = queue.front();
      queue.pop_front();
      for (const auto& [v, c] : cap[u])
        if (c > 0 && prev[v] == -2) {
          prev[v] = u;
          queue.push_back(v);
        }
    }
    if (prev[sink] == -2) {
      ref.outside.assign(n, 0);
      for (std::int64_t i = 0; i < n; ++i)
        if (node[i] >= 0 && prev[node[i]] != -2) ref.outside[i] = 1;
      return ref;
    }
    for (std::int64_t v = sink; v != source; v = prev[v]) {
      cap[prev[v]][v] -= 1;
      cap[v][prev[v]] += 1;
    }
    ++ref.cut;
  }
}

std::vector<Element> random_voxels(Dims dims, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<Element> voxels(dims.count());
  // Blobs of each state so that the cut has something to separate.
  const float cx = u(rng) * dims.x, cy = u(rng) * dims.y, cz = u(rng) * dims.z;
  const float r = (0.25f + 0.2f * u(rng)) * dims.x;
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x) {
        const float d = std::sqrt((x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz)) - r;
        Element e = Element::unseen();
        const float p = u(rng);
        if (std::abs(d) < 1.5f && p < 0.7f) {
          e = Element::seen(d, 1.0f, {0, 0, 1});
        } else if (d > 1.5f && p < 0.5f) {
          e = Element::empty();
        } else if (p < 0.05f) {
          e = Element::empty();
        }
        voxels[(std::int64_t{z} * dims.y + y) * dims.x + x] = e;
      }
  return voxels;
}

Volume make_volume(const std::vector<Element>& voxels, Dims dims) {
  Volume vol(dims, 0.001, {0, 0, 0});
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      vol.write_line(y, z, std::span(voxels).subspan((std::int64_t{z} * dims.y + y) * dims.x, dims.x));
  return vol;
}

void expect_matches_reference(Dims dims, std::uint32_t seed, std::optional<Box> box) {
  std::mt19937 rng(seed);
  const auto voxels = random_voxels(dims, rng);
  Volume vol = make_volume(voxels, dims);
  const Box used = box ? *box : Box::of(dims);
  const Reference ref = reference_cut(voxels, dims, used);
  const MinCutStats stats = fill_mincut(vol, {.box = box});
  EXPECT_EQ(stats.cut_faces, ref.cut) << "seed " << seed;
  EXPECT_GT(stats.nodes, 0);
  std::int64_t outside = 0, mismatches = 0;
  std::vector<Element> line(dims.x);
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y) {
      vol.read_line(y, z, line);
      for (int x = 0; x < dims.x; ++x) {
        const std::int64_t i = (std::int64_t{z} * dims.y + y) * dims.x + x;
        const Element expected = ref.outside[i] ? Element::empty() : voxels[i];
        if (!(line[x] == expected)) ++mismatches;
        outside += ref.outside[i];
      }
    }
  EXPECT_EQ(mismatches, 0) << "seed " << seed;
  EXPECT_EQ(stats.outside, outside) << "seed " << seed;
}

// The number of voxel faces between the two sides of the labelling that
// `vol` (after fill_mincut) holds, counting only faces at an UNSEEN voxel of
// the original volume: the value of the cut that was made.
std::int64_t cut_of_labelling(const std::vector<Element>& before, const Volume& after, Dims dims) {
  std::vector<Element> now(dims.count());
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      after.read_line(y, z, std::span(now).subspan((std::int64_t{z} * dims.y + y) * dims.x, dims.x));
  auto index = [&](int x, int y, int z) { return (std::int64_t{z} * dims.y + y) * dims.x + x; };
  auto outside = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= dims.x || y >= dims.y || z >= dims.z) return true;
    const Element& e = now[index(x, y, z)];
    return e.state == State::kEmpty || (e.state == State::kSeen && e.distance_q > 0);
  };
  const int dx[6] = {1, -1, 0, 0, 0, 0}, dy[6] = {0, 0, 1, -1, 0, 0}, dz[6] = {0, 0, 0, 0, 1, -1};
  std::int64_t faces = 0;
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x) {
        if (before[index(x, y, z)].state != State::kUnseen) continue;
        for (int d = 0; d < 6; ++d) {
          const int nx = x + dx[d], ny = y + dy[d], nz = z + dz[d];
          const bool inside_grid = nx >= 0 && ny >= 0 && nz >= 0 && nx < dims.x && ny < dims.y && nz < dims.z;
          // A face between two UNSEEN voxels is seen from both: count it once.
          if (inside_grid && before[index(nx, ny, nz)].state == State::kUnseen && d % 2 == 1) continue;
          if (outside(x, y, z) != outside(nx, ny, nz)) ++faces;
        }
      }
  return faces;
}

// Coarse to fine is not exact, but its cut is a real cut of the labelling
// it makes, never below the optimum and close to it.
TEST(FillMinCut, CoarseToFineCutIsNearTheOptimum) {
  for (const int factor : {2, 3, 4}) {
    std::int64_t optimum = 0, found = 0;
    for (std::uint32_t seed = 200; seed < 230; ++seed) {
      std::mt19937 rng(seed);
      const Dims dims{14, 13, 15};
      const auto voxels = random_voxels(dims, rng);
      Volume vol = make_volume(voxels, dims);
      const std::int64_t best = reference_cut(voxels, dims, Box::of(dims)).cut;
      const MinCutStats stats = fill_mincut(vol, {.coarse_factor = factor});
      EXPECT_EQ(stats.coarse_factor, factor);
      EXPECT_EQ(stats.cut_faces, cut_of_labelling(voxels, vol, dims)) << "seed " << seed;
      EXPECT_GE(stats.cut_faces, best) << "seed " << seed;
      optimum += best;
      found += stats.cut_faces;
    }
    EXPECT_LE(found, optimum * 1.05) << "factor " << factor;
  }
}

TEST(FillMinCut, MatchesReferenceOnRandomVolumes) {
  for (std::uint32_t seed = 1; seed <= 40; ++seed) {
    const int n = 5 + static_cast<int>(seed % 8);
    expect_matches_reference({n, n + 1, n + 2}, seed, std::nullopt);
  }
}

TEST(FillMinCut, MatchesReferenceWithBoxes) {
  for (std::uint32_t seed = 100; seed < 120; ++seed) {
    const Dims dims{10, 9, 11};
    const Box box{static_cast<int>(seed % 3), 7, 1, 8, static_cast<int>(seed % 4), 10};
    expect_matches_reference(dims, seed, box);
  }
}

// A closed shell with a hole: the UNSEEN inside stays UNSEEN (capped), the
// UNSEEN space around it that no view carved becomes EMPTY.
TEST(FillMinCut, CapsAHoleInsteadOfLeaking) {
  const Dims dims{24, 24, 24};
  std::vector<Element> voxels(dims.count(), Element::unseen());
  auto at = [&](int x, int y, int z) -> Element& { return voxels[(std::int64_t{z} * dims.y + y) * dims.x + x]; };
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x) {
        const float d = std::sqrt(float((x - 12) * (x - 12) + (y - 12) * (y - 12) + (z - 12) * (z - 12))) - 7.0f;
        const bool hole = z < 9 && std::abs(x - 12) < 4 && std::abs(y - 12) < 4;  // the unseen base
        if (std::abs(d) <= 1.0f && !hole)
          at(x, y, z) = Element::seen(d, 1, {0, 0, 1});
        else if (d > 1.0f && z > 12)
          at(x, y, z) = Element::empty();  // carved from above only
      }
  Volume vol = make_volume(voxels, dims);
  const MinCutStats stats = fill_mincut(vol);
  EXPECT_GT(stats.outside, 0);
  std::vector<Element> line(dims.x);
  vol.read_line(12, 12, line);
  EXPECT_EQ(line[12].state, State::kUnseen);  // the centre stays inside
  vol.read_line(1, 1, line);
  EXPECT_EQ(line[1].state, State::kEmpty);  // below, never carved: outside now
}

TEST(FillMinCut, CoarseToFineCapsTheHoleLikeTheExactCut) {
  const Dims dims{40, 40, 40};
  std::vector<Element> voxels(dims.count(), Element::unseen());
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x) {
        const float d = std::sqrt(float((x - 20) * (x - 20) + (y - 20) * (y - 20) + (z - 20) * (z - 20))) - 12.0f;
        const bool hole = z < 14 && std::abs(x - 20) < 6 && std::abs(y - 20) < 6;
        Element& e = voxels[(std::int64_t{z} * dims.y + y) * dims.x + x];
        if (std::abs(d) <= 1.5f && !hole)
          e = Element::seen(d, 1, {0, 0, 1});
        else if (d > 1.5f && z > 18)
          e = Element::empty();
      }
  Volume exact = make_volume(voxels, dims);
  Volume coarse = make_volume(voxels, dims);
  const MinCutStats a = fill_mincut(exact, {.coarse_factor = 1});
  const MinCutStats b = fill_mincut(coarse, {.coarse_factor = 4});
  EXPECT_EQ(a.cut_faces, b.cut_faces);
  EXPECT_EQ(a.outside, b.outside);
  EXPECT_LT(b.nodes, a.nodes);  // the exact graph of coarse to fine is smaller
  std::vector<Element> la(dims.x), lb(dims.x);
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y) {
      exact.read_line(y, z, la);
      coarse.read_line(y, z, lb);
      ASSERT_EQ(la, lb) << "line y=" << y << " z=" << z;
    }
}

// Many separate holes make many independent components of the exact
// graph, which are solved side by side: every thread count, and the exact
// solve, must label each voxel the same, and the cut must match the
// reference.
TEST(FillMinCut, SameLabellingForAnyThreadCount) {
  const Dims dims{36, 30, 34};
  std::mt19937 rng(5);
  std::vector<Element> voxels = random_voxels(dims, rng);
  for (int k = 0; k < 60; ++k) {  // specks of UNSEEN in carved space: components of their own
    const int x = static_cast<int>(rng() % dims.x), y = static_cast<int>(rng() % dims.y),
              z = static_cast<int>(rng() % dims.z);
    voxels[(std::int64_t{z} * dims.y + y) * dims.x + x] = Element::unseen();
  }
  const Reference ref = reference_cut(voxels, dims, Box::of(dims));
  std::vector<std::vector<Element>> results;
  for (const int threads : {1, 2, 3}) {
    Volume vol = make_volume(voxels, dims);
    const MinCutStats stats = fill_mincut(vol, {.coarse_factor = 1, .threads = threads});
    EXPECT_EQ(stats.cut_faces, ref.cut) << threads << " threads";
    std::vector<Element> all(dims.count());
    for (int z = 0; z < dims.z; ++z)
      for (int y = 0; y < dims.y; ++y)
        vol.read_line(y, z, std::span(all).subspan((std::int64_t{z} * dims.y + y) * dims.x, dims.x));
    results.push_back(std::move(all));
  }
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const Element expected = ref.outside[i] ? Element::empty() : voxels[i];
    ASSERT_EQ(results[0][i], expected) << "voxel " << i;
    ASSERT_EQ(results[1][i], expected) << "voxel " << i;
    ASSERT_EQ(results[2][i], expected) << "voxel " << i;
  }
}

// The graphs are built in slabs of z side by side (64 lines for the coarse
// graph of factor 4, 16 for the exact one): a volume of several slabs of
// each, coarse to fine, labels every voxel the same on 1, 2 and 3 threads.
TEST(FillMinCut, CoarseToFineSameLabellingForAnyThreadCount) {
  const Dims dims{20, 18, 150};
  std::mt19937 rng(9);
  const std::vector<Element> voxels = random_voxels(dims, rng);
  std::vector<std::vector<Element>> results;
  std::vector<std::int64_t> cuts;
  for (const int threads : {1, 2, 3}) {
    Volume vol = make_volume(voxels, dims);
    const MinCutStats stats = fill_mincut(vol, {.coarse_factor = 4, .threads = threads});
    EXPECT_EQ(stats.cut_faces, cut_of_labelling(voxels, vol, dims)) << threads << " threads";
    EXPECT_GT(stats.coarse_nodes, 0);
    cuts.push_back(stats.cut_faces);
    std::vector<Element> all(dims.count());
    for (int z = 0; z < dims.z; ++z)
      for (int y = 0; y < dims.y; ++y)
        vol.read_line(y, z, std::span(all).subspan((std::int64_t{z} * dims.y + y) * dims.x, dims.x));
    results.push_back(std::move(all));
  }
  EXPECT_GT(cuts[0], 0);
  for (std::size_t t = 1; t < results.size(); ++t) {
    EXPECT_EQ(cuts[t], cuts[0]);
    for (std::size_t i = 0; i < voxels.size(); ++i) ASSERT_EQ(results[t][i], results[0][i]) << "voxel " << i;
  }
}

TEST(FillMinCut, BadOptionsThrow) {
  Volume vol({4, 4, 4}, 0.001, {0, 0, 0});
  EXPECT_THROW(fill_mincut(vol, {.box = Box{3, 1, 0, 3, 0, 3}}), InputError);
  EXPECT_THROW(fill_mincut(vol, {.coarse_factor = 9}), InputError);
  EXPECT_THROW(fill_mincut(vol, {.coarse_factor = -1}), InputError);
}

}  // namespace
}  // namespace holefill::fill
