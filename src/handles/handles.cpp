// Locating handles by thinning (fill plugs, cut membranes), checking each
// repair on its own, and removing the allowed ones smallest first.
#include "handles/handles.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/parallel.h"
#include "handles/detail/mesh_loops.h"
#include "handles/detail/reeb_sweep.h"
#include "handles/detail/solid_grid.h"

namespace holefill::handles {

const RepairSite& Handle::cheaper() const {
  if (fill && cut) return fill->voxels <= cut->voxels ? *fill : *cut;
  return fill ? *fill : *cut;
}

namespace {

using detail::Components;
using detail::kCandidate;
using detail::kFlippable;
using detail::kFlippableBits;
using detail::kInside;
using detail::kMark;
using detail::kOrigInside;
using detail::kQueued;
using detail::SolidGrid;

// Cube bits of the six face neighbours, and masks of the 6- and
// 18-neighbourhoods.
constexpr std::array<int, 6> kFaceBits{4, 10, 12, 14, 16, 22};
constexpr Cube kFace6 = [] {
  Cube m = 0;
  for (int b : kFaceBits) m |= Cube{1} << b;
  return m;
}();
constexpr Cube kEdge18 = ((1u << 27) - 1) & ~((1u << 0) | (1u << 2) | (1u << 6) | (1u << 8) | (1u << 18) | (1u << 20) |
                                              (1u << 24) | (1u << 26) | (1u << 13));

// An open-addressing map from voxel index to a small id, for searches that
// visit few voxels of a large grid.
class IndexMap {
 public:
  IndexMap() { reset(1024); }
  void reset(std::size_t capacity) {
    keys_.assign(capacity, kEmpty);
    values_.assign(capacity, 0);
    size_ = 0;
  }
  // The value stored for key, or nullptr.
  std::uint32_t* find(std::size_t key) {
    for (std::size_t s = slot(key);; s = (s + 1) & (keys_.size() - 1)) {
      if (keys_[s] == key) return &values_[s];
      if (keys_[s] == kEmpty) return nullptr;
    }
  }
  void insert(std::size_t key, std::uint32_t value) {
    if (2 * (size_ + 1) > keys_.size()) grow();
    std::size_t s = slot(key);
    while (keys_[s] != kEmpty) s = (s + 1) & (keys_.size() - 1);
    keys_[s] = key;
    values_[s] = value;
    ++size_;
  }
  std::size_t size() const { return size_; }

 private:
  static constexpr std::size_t kEmpty = ~std::size_t{0};
  std::size_t slot(std::size_t key) const { return (key * 0x9E3779B97F4A7C15ull >> 20) & (keys_.size() - 1); }
  void grow() {
    std::vector<std::size_t> keys = std::move(keys_);
    std::vector<std::uint32_t> values = std::move(values_);
    reset(keys.size() * 2);
    for (std::size_t s = 0; s < keys.size(); ++s)
      if (keys[s] != kEmpty) insert(keys[s], values[s]);
  }
  std::vector<std::size_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t size_ = 0;
};

// True if all `seeds` (voxels on side `inside`) are connected through that
// side: 6-connected for the inside, 18-connected for the outside, where the
// grid's border counts as one connected exterior. A multi-source search
// grows every seed's region at once and merges regions that meet; it fails
// as soon as a region other than the exterior runs out of frontier, or
// after `budget` voxels (so a failure may be a false alarm, never a false
// success).
bool seeds_connected(const SolidGrid& grid, std::span<const std::size_t> seeds, bool inside, std::int64_t budget) {
  if (seeds.size() <= 1) return true;
  const auto& off = grid.neighbour_offsets();
  const Cube adjacency = inside ? kFace6 : kEdge18;
  const auto exterior = static_cast<std::uint32_t>(seeds.size());
  std::vector<std::uint32_t> parent(seeds.size() + 1);
  std::vector<std::int64_t> frontier(seeds.size() + 1, 0);
  std::vector<std::uint8_t> has_seed(seeds.size() + 1, 1);
  has_seed[exterior] = 0;
  for (std::uint32_t s = 0; s <= exterior; ++s) parent[s] = s;
  auto find = [&](std::uint32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  std::size_t groups = seeds.size();  // roots holding a seed
  auto unite = [&](std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (has_seed[a] && has_seed[b]) --groups;
    if (b == exterior || (a != exterior && a > b)) std::swap(a, b);  // the exterior stays a root
    parent[b] = a;
    frontier[a] += frontier[b];
    has_seed[a] = has_seed[a] || has_seed[b];
  };
  auto exhausted = [&](std::uint32_t root) { return root != exterior && frontier[root] == 0; };
  IndexMap label;
  std::vector<std::pair<std::size_t, std::uint32_t>> queue;
  for (std::uint32_t s = 0; s < seeds.size(); ++s) {
    if (std::uint32_t* l = label.find(seeds[s])) {
      unite(*l, s);
      continue;
    }
    label.insert(seeds[s], s);
    queue.emplace_back(seeds[s], s);
    ++frontier[s];
  }
  for (std::size_t head = 0; head < queue.size(); ++head) {
    if (groups == 1) return true;
    const auto [i, id] = queue[head];
    --frontier[find(id)];
    if (grid.on_border(i)) {
      unite(id, exterior);
    } else {
      for (int b = 0; b < 27; ++b) {
        if (!(adjacency & (Cube{1} << b))) continue;
        const std::size_t j = i + off[b];
        if (grid.is_inside(j) != inside) continue;
        if (std::uint32_t* l = label.find(j)) {
          unite(*l, id);
          continue;
        }
        label.insert(j, find(id));
        queue.emplace_back(j, find(id));
        ++frontier[find(id)];
        if (static_cast<std::int64_t>(label.size()) > budget) return false;
      }
    }
    if (groups > 1 && exhausted(find(id))) return false;
  }
  return groups == 1;
}

struct Site {
  Repair repair;
  std::vector<std::size_t> voxels;
};

// Flips voxel i to the other side; returns the change of half the mesh's
// Euler characteristic (euler_change, signed for the direction).
int flip(SolidGrid& grid, std::size_t i) {
  const int change = euler_change(grid.cube(i));
  const bool to_inside = !grid.is_inside(i);
  grid.toggle(i, kInside);
  return to_inside ? change : -change;
}

// False if none of the 8 voxels from x (a multiple of 8) of `row` may be a
// seed: none is flippable, or they and their 6 neighbours (in the rows
// round it, `around`, and in x) all have the same inside bit.
bool maybe_boundary(const SolidGrid::Row& row, const std::array<SolidGrid::Row, 4>& around, int x,
                    std::uint64_t flippable_bits) {
  using detail::kInsideBits;
  const std::uint64_t w = row.word(x);
  if ((w & flippable_bits) == 0) return false;
  const std::uint64_t in = w & kInsideBits;
  if (in != 0 && in != kInsideBits) return true;
  for (const SolidGrid::Row& r : around)
    if ((r.word(x) & kInsideBits) != in) return true;
  const std::uint8_t inside = in != 0 ? kInside : 0;
  return (row[x - 1] & kInside) != inside || (row[x + 8] & kInside) != inside;
}

// Regrowing a solid by simple voxels needs a start in every piece: a piece
// that the cut candidates cover entirely (thinner than the radius all
// over) keeps its deepest candidate out of the search.
void keep_a_core_in_every_piece(SolidGrid& grid, const std::vector<std::vector<std::size_t>>& layers) {
  const Components solid = detail::label_components(grid, true);
  std::vector<std::size_t> row_first(static_cast<std::size_t>(grid.ny()) * grid.nz() + 1, 0);
  for (const Components::Run& run : solid.runs) ++row_first[std::size_t(run.y) + std::size_t(grid.ny()) * run.z + 1];
  for (std::size_t r = 1; r < row_first.size(); ++r) row_first[r] += row_first[r - 1];
  auto component_of = [&](std::size_t i) {
    const auto [x, y, z] = grid.coords(i);
    const std::size_t row = std::size_t(y) + std::size_t(grid.ny()) * z;
    for (std::size_t o = row_first[row]; o < row_first[row + 1]; ++o)
      if (solid.runs[o].x0 <= x && x <= solid.runs[o].x1) return solid.runs[o].component;
    return UINT32_MAX;
  };
  std::vector<std::uint8_t> has_core(solid.voxels.size(), 0);
  for (const Components::Run& run : solid.runs) {
    if (has_core[run.component]) continue;
    const std::size_t base = grid.index(0, run.y, run.z);
    for (int x = run.x0; x <= run.x1; ++x)
      if (!(grid[base + x] & kCandidate)) {
        has_core[run.component] = 1;
        break;
      }
  }
  for (std::size_t l = layers.size(); l-- > 0;)
    for (std::size_t i : layers[l]) {
      const std::uint32_t c = component_of(i);
      if (c != UINT32_MAX && !has_core[c]) {
        has_core[c] = 1;
        grid.remove(i, kCandidate);
      }
    }
}

// The seeds of both searches, in scan order: flippable outside voxels with
// a face neighbour inside (fill), flippable inside voxels with one outside
// (cut). find_sites leaves the grid as it found it, so one scan serves both.
struct Seeds {
  std::vector<std::size_t> fill, cut;
};

Seeds find_seeds(const SolidGrid& grid, bool fills, bool cuts) {
  // Plane by plane in parallel (the scan only reads), in scan order.
  auto scan_plane = [&](int z, auto&& emit) {
    for (int y = 1; y + 1 < grid.ny(); ++y) {
      const std::size_t base = grid.index(0, y, z);
      const SolidGrid::Row row = grid.row(y, z);
      const std::array<SolidGrid::Row, 4> around{grid.row(y - 1, z), grid.row(y + 1, z), grid.row(y, z - 1),
                                                 grid.row(y, z + 1)};
      for (int x = 1; x + 1 < grid.nx(); ++x) {
        // Seeds lie where the inside bit changes: skip 8 voxels at a time
        // while they and their face neighbours agree, or none may flip.
        if ((x & 7) == 0)
          while (x + 9 < grid.nx() && !maybe_boundary(row, around, x, kFlippableBits)) x += 8;
        const std::uint8_t f = row[x];
        if (!(f & kFlippable)) continue;
        const bool inside = f & kInside;
        if (inside ? !cuts : !fills) continue;
        bool boundary = bool(row[x - 1] & kInside) != inside || bool(row[x + 1] & kInside) != inside;
        for (const SolidGrid::Row& r : around) boundary = boundary || bool(r[x] & kInside) != inside;
        if (boundary) emit(base + x, inside);
      }
    }
  };
  // Each plane's seeds in its own lists, then joined in plane order.
  std::vector<Seeds> plane_seeds(static_cast<std::size_t>(std::max(1, grid.nz())));
  tbb::parallel_for(1, grid.nz() - 1, [&](int z) {
    Seeds& own = plane_seeds[static_cast<std::size_t>(z)];
    scan_plane(z, [&](std::size_t i, bool inside) { (inside ? own.cut : own.fill).push_back(i); });
  });
  Seeds seeds;
  std::size_t fill = 0, cut = 0;
  for (const Seeds& p : plane_seeds) {
    fill += p.fill.size();
    cut += p.cut.size();
  }
  seeds.fill.reserve(fill);
  seeds.cut.reserve(cut);
  for (Seeds& p : plane_seeds) {
    seeds.fill.insert(seeds.fill.end(), p.fill.begin(), p.fill.end());
    seeds.cut.insert(seeds.cut.end(), p.cut.begin(), p.cut.end());
    p = {};
  }
  return seeds;
}

// The plugs (kFill) or membranes (kCut) that thinning leaves, grown from
// `seeds` (find_seeds): see handles.h.
std::vector<Site> find_sites(SolidGrid& grid, Repair repair, int radius, std::vector<std::size_t> seeds) {
  const bool grow_inside = repair == Repair::kFill;  // fill: candidates are outside voxels made inside
  const auto& off = grid.neighbour_offsets();
  // Layers of candidates by distance (6-connected steps) from the other side.
  std::vector<std::vector<std::size_t>> layers(static_cast<std::size_t>(radius) + 1);
  layers[1] = std::move(seeds);
  for (std::size_t i : layers[1]) grid.add(i, kCandidate);
  // The growth never enters the grid's outermost shell.
  for (int l = 1; l < radius; ++l)
    for (std::size_t i : layers[l])
      for (int b : kFaceBits) {
        const std::size_t j = i + off[b];
        const std::uint8_t f = grid[j];
        if ((f & kCandidate) || !(f & kFlippable) || bool(f & kInside) == grow_inside || grid.on_border(j)) continue;
        grid.add(j, kCandidate);
        layers[l + 1].push_back(j);
      }
  if (!grow_inside) keep_a_core_in_every_piece(grid, layers);
  for (const auto& layer : layers)
    for (std::size_t i : layer)
      if (grid[i] & kCandidate) grid.toggle(i, kInside);

  // Thinning, the outermost layer first. A voxel that was not simple is
  // tried again whenever a neighbour flips back; kMark = tried once, so
  // that deeper layers keep their turn.
  for (int l = radius; l >= 1; --l) {
    std::vector<std::size_t> queue;
    for (std::size_t i : layers[l])
      if (grid[i] & kCandidate) {
        grid.add(i, kQueued);
        queue.push_back(i);
      }
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const std::size_t i = queue[head];
      grid.set(i, static_cast<std::uint8_t>((grid[i] & ~kQueued) | kMark));
      if (bool(grid[i] & kInside) == bool(grid[i] & kOrigInside)) continue;
      const std::array<std::uint8_t, 27> around = grid.neighbourhood(i);
      if (!is_simple(SolidGrid::inside_mask(around))) continue;
      grid.toggle(i, kInside);  // now on its original side: not queued again
      for (int b = 0; b < 27; ++b) {
        if (b == 13) continue;
        const std::size_t j = i + off[b];
        const std::uint8_t f = around[b];
        if ((f & (kCandidate | kMark | kQueued)) == (kCandidate | kMark) &&
            bool(f & kInside) != bool(f & kOrigInside)) {
          grid.add(j, kQueued);
          queue.push_back(j);
        }
      }
    }
  }

  // What stayed flipped, in 26-connected pieces.
  std::vector<Site> sites;
  for (const auto& layer : layers)
    for (std::size_t seed : layer) {
      if (!(grid[seed] & kCandidate) || (grid[seed] & kQueued) ||
          bool(grid[seed] & kInside) == bool(grid[seed] & kOrigInside))
        continue;
      Site site{repair, {seed}};
      grid.add(seed, kQueued);
      for (std::size_t head = 0; head < site.voxels.size(); ++head) {
        const std::array<std::uint8_t, 27> around = grid.neighbourhood(site.voxels[head]);
        for (int b = 0; b < 27; ++b) {
          const std::size_t j = site.voxels[head] + off[b];
          const std::uint8_t f = around[b];
          if ((f & kCandidate) && !(f & kQueued) && bool(f & kInside) != bool(f & kOrigInside)) {
            grid.add(j, kQueued);
            site.voxels.push_back(j);
          }
        }
      }
      sites.push_back(std::move(site));
    }
  for (const auto& layer : layers)
    for (std::size_t i : layer) {
      auto f = static_cast<std::uint8_t>(grid[i] & ~(kCandidate | kQueued | kMark));
      if (bool(f & kInside) != bool(f & kOrigInside)) f ^= kInside;
      grid.set(i, f);
    }
  return sites;
}

// The neighbours of a site on the side that must stay connected: the
// outside around a plug (18-neighbours), the inside around a membrane
// (6-neighbours). Call with the site applied.
std::vector<std::size_t> site_neighbours(const SolidGrid& grid, const Site& site) {
  const bool want_inside = site.repair == Repair::kCut;
  const auto& off = grid.neighbour_offsets();
  std::vector<std::size_t> out;
  const Cube adjacency = want_inside ? kFace6 : kEdge18;
  for (std::size_t i : site.voxels)
    for (int b = 0; b < 27; ++b) {
      if (!(adjacency & (Cube{1} << b))) continue;
      const std::size_t j = i + off[b];
      if (grid.is_inside(j) == want_inside) out.push_back(j);
    }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Flips a site's voxels back (each flip is its own inverse).
void revert(SolidGrid& grid, const Site& site) {
  for (std::size_t i : site.voxels) grid.toggle(i, kInside);
}

// Budget of a connectivity search, voxels.
constexpr std::int64_t kSearchBudget = 8'000'000;

// Whether the site joins one piece of the side it goes to (the inside for
// a fill, by 6-neighbours; the outside for a cut, by 18-neighbours), and
// all of it joins that piece. Otherwise it merged two pieces, or a voxel of
// it touched its new side by a corner only and became a piece or a cavity
// of its own, and the Euler count can take either for a handle removed:
// the mesh loops' cross-sections did, on random volumes. Call with the site
// applied; the grid is left so.
bool joins_one_piece(SolidGrid& grid, const Site& site) {
  const bool inside = site.repair == Repair::kFill;
  const auto& off = grid.neighbour_offsets();
  const Cube adjacency = inside ? kFace6 : kEdge18;
  std::vector<std::size_t> sides;
  for (std::size_t i : site.voxels)
    for (int b = 0; b < 27; ++b)
      if ((adjacency & (Cube{1} << b)) && grid.is_inside(i + off[b]) == inside) sides.push_back(i + off[b]);
  std::sort(sides.begin(), sides.end());
  sides.erase(std::unique(sides.begin(), sides.end()), sides.end());
  std::vector<std::size_t> all = sides;
  all.insert(all.end(), site.voxels.begin(), site.voxels.end());
  if (!seeds_connected(grid, all, inside, kSearchBudget)) return false;
  // Without the site, its neighbours of that side (not the site's own
  // voxels) must already be one piece.
  std::erase_if(
      sides, [&](std::size_t i) { return std::find(site.voxels.begin(), site.voxels.end(), i) != site.voxels.end(); });
  revert(grid, site);
  const bool one = sides.empty() || seeds_connected(grid, sides, inside, kSearchBudget);
  revert(grid, site);
  return one;
}

// Applies a site whose voxels are all on their original side; returns the
// genus change (negative: handles removed) if it lowers the genus without
// changing the pieces or cavities, else reverts it and returns 0.
int try_apply(SolidGrid& grid, const Site& site) {
  for (std::size_t i : site.voxels)
    if (bool(grid[i] & kInside) != bool(grid[i] & kOrigInside)) return 0;
  int chi_change = 0;
  for (std::size_t i : site.voxels) chi_change += flip(grid, i);
  if (chi_change >= 1) {
    // No neighbours on the side that must stay connected: the site is a
    // whole piece or a whole cavity, not a handle.
    const std::vector<std::size_t> seeds = site_neighbours(grid, site);
    if (!seeds.empty() && seeds_connected(grid, seeds, site.repair == Repair::kCut, kSearchBudget) &&
        joins_one_piece(grid, site))
      return -chi_change;
  }
  revert(grid, site);
  return 0;
}

// The length of the closed loop through the rim voxels, in voxels: the
// rim is ordered by angle around its centroid in its best-fit plane (the
// plane of the two largest principal directions) and walked as a polygon.
// Rims are disk boundaries, so the angular order is the loop's order.
double loop_length_voxels(const std::vector<std::array<double, 3>>& rim) {
  if (rim.size() < 3) return static_cast<double>(rim.size());
  std::array<double, 3> c{};
  for (const auto& p : rim)
    for (int a = 0; a < 3; ++a) c[a] += p[a] / static_cast<double>(rim.size());
  double m[3][3] = {};
  for (const auto& p : rim)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) m[a][b] += (p[a] - c[a]) * (p[b] - c[b]);
  // Largest principal direction by power iteration, then the largest in
  // the plane orthogonal to it.
  auto principal = [&](std::array<double, 3> v, const std::array<double, 3>* orth) {
    for (int it = 0; it < 64; ++it) {
      std::array<double, 3> w{};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) w[a] += m[a][b] * v[b];
      if (orth) {
        const double d = w[0] * (*orth)[0] + w[1] * (*orth)[1] + w[2] * (*orth)[2];
        for (int a = 0; a < 3; ++a) w[a] -= d * (*orth)[a];
      }
      const double len = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      if (!(len > 0)) return v;
      for (int a = 0; a < 3; ++a) v[a] = w[a] / len;
    }
    return v;
  };
  const std::array<double, 3> u = principal({0.57, 0.58, 0.59}, nullptr);
  std::array<double, 3> start{-u[1], u[0], 0.3};
  const double d0 = start[0] * u[0] + start[1] * u[1] + start[2] * u[2];
  for (int a = 0; a < 3; ++a) start[a] -= d0 * u[a];
  const std::array<double, 3> v = principal(start, &u);
  std::vector<std::pair<double, std::size_t>> order;
  for (std::size_t k = 0; k < rim.size(); ++k) {
    double pu = 0, pv = 0;
    for (int a = 0; a < 3; ++a) {
      pu += (rim[k][a] - c[a]) * u[a];
      pv += (rim[k][a] - c[a]) * v[a];
    }
    order.emplace_back(std::atan2(pv, pu), k);
  }
  std::sort(order.begin(), order.end());
  double length = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const auto& p = rim[order[k].second];
    const auto& q = rim[order[(k + 1) % order.size()].second];
    length += std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
  }
  return length;
}

RepairSite describe(const SolidGrid& grid, const Site& site, const volume::Volume& volume) {
  RepairSite out;
  out.repair = site.repair;
  out.voxels = static_cast<std::int64_t>(site.voxels.size());
  const double h = volume.voxel_size_m();
  const auto origin = volume.origin_m();
  const auto offset = grid.offset();
  const auto& off = grid.neighbour_offsets();
  std::array<double, 3> sum{};
  Box box{INT32_MAX, INT32_MIN, INT32_MAX, INT32_MIN, INT32_MAX, INT32_MIN};
  // Rim: voxels of the site face-adjacent to the side it does not come from
  // (the solid around a plug, the outside around a membrane).
  const bool rim_inside = site.repair == Repair::kFill;
  std::vector<std::array<double, 3>> rim;
  for (std::size_t i : site.voxels) {
    const auto c = grid.coords(i);
    const int x = c[0] + offset[0], y = c[1] + offset[1], z = c[2] + offset[2];
    sum[0] += x;
    sum[1] += y;
    sum[2] += z;
    box = {std::min(box.x0, x), std::max(box.x1, x), std::min(box.y0, y),
           std::max(box.y1, y), std::min(box.z0, z), std::max(box.z1, z)};
    switch (grid.evidence(i)) {
      case volume::State::kEmpty: ++out.evidence.empty; break;
      case volume::State::kUnseen: ++out.evidence.unseen; break;
      case volume::State::kSeen: ++out.evidence.seen; break;
    }
    for (int b : kFaceBits) {
      const std::uint8_t f = grid[i + off[b]];
      if (bool(f & kOrigInside) == rim_inside && bool(f & kOrigInside) == bool(f & kInside)) {
        ++out.loop_voxels;
        rim.push_back({static_cast<double>(x), static_cast<double>(y), static_cast<double>(z)});
        break;
      }
    }
  }
  const double n = static_cast<double>(site.voxels.size());
  // A rim of a few voxels has no useful polygon: a loop is at least the
  // perimeter of a disk of the site's area (4 voxel edges for one voxel).
  const double polygon = loop_length_voxels(rim);
  out.loop_m = (rim.size() < 8 ? std::max(polygon, 2 * std::sqrt(std::numbers::pi * n)) : polygon) * h;
  out.position_m = {static_cast<float>(origin[0] + h * sum[0] / n), static_cast<float>(origin[1] + h * sum[1] / n),
                    static_cast<float>(origin[2] + h * sum[2] / n)};
  out.box = box;
  out.area_m2 = n * h * h;
  return out;
}

// The evidence rule's verdict on each voxel of a site, read from the volumes
// (each line once: grid order keeps a line's voxels together).
bool site_allowed(const SolidGrid& grid, const Site& site, const volume::Volume& filled, const EvidenceRule& rule,
                  const volume::Volume* weak_evidence, bool unresolved = false) {
  const auto offset = grid.offset();
  std::vector<volume::Element> line(static_cast<std::size_t>(filled.dims().x));
  std::vector<volume::State> weak(static_cast<std::size_t>(filled.dims().x), volume::State::kEmpty);
  std::vector<std::size_t> voxels = site.voxels;
  std::sort(voxels.begin(), voxels.end());
  std::array<int, 2> loaded{-1, -1};
  for (std::size_t i : voxels) {
    const auto c = grid.coords(i);
    const int x = c[0] + offset[0], y = c[1] + offset[1], z = c[2] + offset[2];
    if (static_cast<int>(grid.evidence(i)) == detail::kBeyond) return false;
    if (loaded != std::array<int, 2>{y, z}) {
      filled.read_line(y, z, line);
      if (weak_evidence) weak_evidence->encoded_line(y, z).decode_states(weak);
      loaded = {y, z};
    }
    if (unresolved && grid.evidence(i) == volume::State::kSeen) continue;
    if (!detail::evidence_allows(rule, line[x], grid.evidence(i), weak[x] == volume::State::kUnseen)) return false;
  }
  return true;
}

void validate(int radius) {
  if (radius < 1 || radius > 64)
    throw InputError("handles: radius_voxels: " + std::to_string(radius) + " not in [1, 64]");
}

std::vector<Site> all_sites(SolidGrid& grid, int radius, bool fills = true, bool cuts_too = true) {
  Seeds seeds = find_seeds(grid, fills, cuts_too);
  std::vector<Site> sites =
      fills ? find_sites(grid, Repair::kFill, radius, std::move(seeds.fill)) : std::vector<Site>{};
  std::vector<Site> cuts =
      cuts_too ? find_sites(grid, Repair::kCut, radius, std::move(seeds.cut)) : std::vector<Site>{};
  sites.insert(sites.end(), std::make_move_iterator(cuts.begin()), std::make_move_iterator(cuts.end()));
  return sites;
}

bool boxes_near(const Box& a, const Box& b, int gap) {
  return a.x0 <= b.x1 + gap && b.x0 <= a.x1 + gap && a.y0 <= b.y1 + gap && b.y0 <= a.y1 + gap && a.z0 <= b.z1 + gap &&
         b.z0 <= a.z1 + gap;
}

// Writes the flips at grid voxels `changed` back to the volume (UNSEEN for
// inside, EMPTY for outside, a SEEN voxel's distance negated).
void write_back(const SolidGrid& grid, std::vector<std::size_t> changed, volume::Volume& volume) {
  std::sort(changed.begin(), changed.end());
  changed.erase(std::unique(changed.begin(), changed.end()), changed.end());
  const auto offset = grid.offset();
  std::vector<volume::Element> line(static_cast<std::size_t>(volume.dims().x));
  for (std::size_t k = 0; k < changed.size();) {
    const auto row = grid.coords(changed[k]);
    const int y = row[1] + offset[1], z = row[2] + offset[2];
    volume.read_line(y, z, line);
    for (; k < changed.size(); ++k) {
      const auto c = grid.coords(changed[k]);
      if (c[1] != row[1] || c[2] != row[2]) break;
      volume::Element& e = line[static_cast<std::size_t>(c[0] + offset[0])];
      const bool was_inside = detail::element_is_inside(e);
      if (was_inside == grid.is_inside(changed[k])) continue;
      if (e.state == volume::State::kSeen)
        e.distance_q = e.distance_q == 0 ? std::int16_t{-1}
                                         : static_cast<std::int16_t>(std::clamp(-int{e.distance_q}, -32767, 32767));
      else
        e = was_inside ? volume::Element::empty() : volume::Element::unseen();
    }
    volume.write_line(y, z, line);
  }
}

}  // namespace

EvidenceRule evidence_rule_for(const volume::Volume& volume, EvidenceRule base) {
  const double disagreement_voxels = volume.evidence().scan_disagreement_m / volume.voxel_size_m();
  base.ambiguous_seen_voxels = std::max(base.ambiguous_seen_voxels, static_cast<float>(disagreement_voxels));
  // A loop round a tunnel one sample wide.
  base.unresolved_loop_m = std::max(base.unresolved_loop_m, std::numbers::pi * volume.evidence().scan_spacing_m);
  return base;
}

volume::Volume unseen_mask(const volume::Volume& v) {
  const Dims d = v.dims();
  volume::Volume mask(d, v.voxel_size_m(), v.origin_m(), volume::Element::empty());
  // Line by line from the runs' sides, planes in parallel (each line is
  // written by one task).
  tbb::parallel_for(0, d.z, [&](int z) {
    std::vector<volume::SideRun> sides;
    std::vector<volume::EncodedLine::Run> runs;
    for (int y = 0; y < d.y; ++y) {
      volume::Element constant;
      if (v.line_is_constant(y, z, &constant) && constant.state != volume::State::kUnseen) continue;
      sides.clear();
      v.encoded_line(y, z).side_runs(sides);
      runs.clear();
      for (std::size_t r = 0; r < sides.size(); ++r) {
        const int end = r + 1 < sides.size() ? sides[r + 1].begin : d.x;
        const volume::Element e =
            sides[r].side == volume::Side::kUnseen ? volume::Element::unseen() : volume::Element::empty();
        const auto count = static_cast<std::uint32_t>(end - sides[r].begin);
        if (!runs.empty() && runs.back().element.state == e.state)
          runs.back().count += count;
        else
          runs.push_back({e, count});
      }
      volume::EncodedLine line = volume::EncodedLine::encode(runs);
      mask.exchange_line(y, z, line);
    }
  });
  return mask;
}

SolidTopology solid_topology(const volume::Volume& volume) {
  const SolidGrid grid(volume, nullptr, EvidenceRule{}, 1);
  return detail::topology_of(grid);
}

HandleReport find_handles(const volume::Volume& filled, const volume::Volume* before_cut,
                          const HandleSearchOptions& opts) {
  validate(opts.radius_voxels);
  if (opts.progress) opts.progress("handles", 0.0);
  SolidGrid grid(filled, before_cut, opts.evidence, opts.radius_voxels + 2, opts.weak_evidence);
  HandleReport report;
  report.voxel_size_m = filled.voxel_size_m();
  report.before = detail::topology_of(grid);
  if (opts.progress) opts.progress("handles", 0.2);
  const std::vector<Site> sites = all_sites(grid, opts.radius_voxels);
  if (opts.progress) opts.progress("handles", 0.7);
  std::vector<RepairSite> fills, cuts;
  for (const Site& site : sites) {
    const int change = try_apply(grid, site);
    if (change == 0) continue;
    revert(grid, site);
    RepairSite r = describe(grid, site, filled);
    r.genus_change = change;
    r.allowed = site_allowed(grid, site, filled, opts.removal_rule, opts.weak_evidence,
                             r.loop_m < opts.removal_rule.unresolved_loop_m);
    (site.repair == Repair::kFill ? fills : cuts).push_back(r);
  }
  // Pair each tunnel loop with the nearest handle loop whose site touches
  // it: the two loops of one handle cross on the surface.
  std::vector<std::uint8_t> cut_used(cuts.size(), 0);
  for (const RepairSite& f : fills) {
    Handle h;
    h.fill = f;
    double best = INFINITY;
    std::size_t best_cut = cuts.size();
    for (std::size_t c = 0; c < cuts.size(); ++c) {
      if (cut_used[c] || !boxes_near(f.box, cuts[c].box, 2)) continue;
      const double d = norm(f.position_m - cuts[c].position_m);
      if (d < best) {
        best = d;
        best_cut = c;
      }
    }
    if (best_cut < cuts.size()) {
      cut_used[best_cut] = 1;
      h.cut = cuts[best_cut];
    }
    report.handles.push_back(h);
  }
  for (std::size_t c = 0; c < cuts.size(); ++c)
    if (!cut_used[c]) report.handles.push_back({cuts[c].position_m, std::nullopt, cuts[c]});
  for (Handle& h : report.handles) h.position_m = h.cheaper().position_m;
  std::stable_sort(report.handles.begin(), report.handles.end(),
                   [](const Handle& a, const Handle& b) { return a.cheaper().voxels < b.cheaper().voxels; });
  report.unlocated = std::max<std::int64_t>(0, report.before.genus - static_cast<std::int64_t>(report.handles.size()));
  if (opts.progress) opts.progress("handles", 1.0);
  return report;
}

namespace {

// Locates the handles left in `filled` after removal, and why each stayed.
void explain_kept(const volume::Volume& filled, const volume::Volume* before_cut, const HandleRemovalOptions& opts,
                  int radius, HandleRemovalStats& stats) {
  const HandleReport left = find_handles(filled, before_cut,
                                         {.radius_voxels = std::clamp(radius, 1, 64),
                                          .evidence = kAnyEvidence,
                                          .removal_rule = opts.evidence,
                                          .weak_evidence = opts.weak_evidence});
  const bool target_reached = opts.genus_target && stats.after.genus <= *opts.genus_target;
  for (const Handle& h : left.handles) {
    bool short_allowed = false, short_forbidden = false;
    for (const std::optional<RepairSite>& site : {h.fill, h.cut}) {
      if (!site || !(site->loop_m < opts.max_loop_m || opts.genus_target)) continue;
      (site->allowed ? short_allowed : short_forbidden) = true;
    }
    const KeptReason reason = target_reached    ? KeptReason::kTargetReached
                              : short_allowed   ? KeptReason::kNoRepair
                              : short_forbidden ? KeptReason::kForbidden
                                                : KeptReason::kLoopTooLong;
    stats.kept.push_back({h, reason});
  }
  stats.kept_unlocated = left.unlocated;
}

}  // namespace

void validate(const HandleRemovalOptions& opts) {
  if (!(opts.max_loop_m > 0) || !std::isfinite(opts.max_loop_m))
    throw InputError("handles: max_loop_m: " + std::to_string(opts.max_loop_m) + " is not a length > 0");
  if (!(opts.min_piece_fraction >= 0 && opts.min_piece_fraction <= 1))
    throw InputError("handles: min_piece_fraction: " + std::to_string(opts.min_piece_fraction) + " not in [0, 1]");
  if (opts.genus_target && *opts.genus_target < 0)
    throw InputError("handles: genus_target: " + std::to_string(*opts.genus_target) + " is negative");
}

namespace {

HandleRemovalStats remove(volume::Volume& filled, const volume::Volume* before_cut, const HandleRemovalOptions& opts) {
  const double h = filled.voxel_size_m();
  const int radius = opts.genus_target ? 16 : search_radius_for(opts.max_loop_m, h);
  if (opts.progress) opts.progress("handles", 0.0);
  SolidGrid grid(filled, before_cut, opts.evidence, radius + 2, opts.weak_evidence);
  HandleRemovalStats stats;
  const Components solid = detail::label_components(grid, true);
  stats.before = detail::topology_of(grid, solid);
  std::vector<std::size_t> changed;  // grid voxels flipped

  // Specks and cavities first, so that the repairs see one solid.
  if (opts.min_piece_fraction > 0) {
    std::int64_t largest = 0;
    for (std::int64_t v : solid.voxels) largest = std::max(largest, v);
    const double keep = opts.min_piece_fraction * static_cast<double>(largest);
    for (std::size_t c = 0; c < solid.voxels.size(); ++c)
      if (static_cast<double>(solid.voxels[c]) < keep) {
        ++stats.specks_removed;
        stats.speck_voxels += solid.voxels[c];
      }
    for (const Components::Run& run : solid.runs)
      if (static_cast<double>(solid.voxels[run.component]) < keep)
        for (int x = run.x0; x <= run.x1; ++x) {
          grid.remove(grid.index(x, run.y, run.z), kInside);
          changed.push_back(grid.index(x, run.y, run.z));
        }
    const Components outside = detail::label_components(grid, false);
    for (std::size_t c = 0; c < outside.voxels.size(); ++c)
      if (!outside.on_border[c]) {
        ++stats.cavities_filled;
        stats.cavity_voxels += outside.voxels[c];
      }
    for (const Components::Run& run : outside.runs)
      if (!outside.on_border[run.component])
        for (int x = run.x0; x <= run.x1; ++x) {
          grid.add(grid.index(x, run.y, run.z), kInside);
          changed.push_back(grid.index(x, run.y, run.z));
        }
    for (std::size_t i : changed)
      grid.set(i, static_cast<std::uint8_t>(grid.is_inside(i) ? grid[i] | kOrigInside : grid[i] & ~kOrigInside));
  }
  if (opts.progress) opts.progress("handles", 0.2);

  // The candidate sites of the method asked for, among the flippable voxels.
  auto find_candidates = [&] {
    using enum HandleMethod;
    const HandleMethod m = opts.method;
    std::vector<Site> sites;
    if (m == kThinning || m == kBoth || m == kAll) sites = all_sites(grid, radius, opts.allow_fill, opts.allow_cut);
    if (m == kReebSweep || m == kBoth || m == kAll)
      for (detail::ReebSite& s :
           detail::reeb_sweep_all_sites(grid, opts.allow_fill, opts.allow_cut, detail::reeb_max_voxels(opts, h)))
        sites.push_back({s.repair, std::move(s.voxels)});
    if (m == kMeshLoops || m == kAll)
      for (detail::MeshLoopSite& s :
           detail::mesh_loop_sites(grid, opts.allow_fill, opts.allow_cut, detail::mesh_loop_max_voxels(opts, h)).sites)
        sites.push_back({s.repair, std::move(s.voxels)});
    return sites;
  };
  // The genus now, kept up to date as sites apply: a search can only lower
  // it, so none runs once it is 0 (the result is the same).
  std::int64_t genus = changed.empty() ? stats.before.genus : detail::topology_of(grid).genus;
  // A site is applied only if it lowers the genus, so a solid without
  // handles skips the searches, which are most of the stage's cost.
  auto searching = [&] { return genus > 0 && !(opts.genus_target && genus <= *opts.genus_target); };
  // Applies the sites under the threshold, fewest voxels first, each only
  // if it removes handles (try_apply); with `judge`, only those whose every
  // voxel the evidence rule allows.
  std::vector<Box> failed;  // grid boxes of the sites that removed no handle
  // unresolved: only the sites whose loop is below opts.evidence.unresolved_loop_m, SEEN voxels free.
  auto apply_sites = [&](const std::vector<Site>& sites, bool judge, bool unresolved = false) {
    struct Candidate {
      std::size_t site;
      RepairSite description;
    };
    std::vector<Candidate> candidates;
    for (std::size_t s = 0; s < sites.size(); ++s) {
      RepairSite r = describe(grid, sites[s], filled);
      if (!opts.genus_target && !(r.loop_m < opts.max_loop_m)) continue;
      if (unresolved && !(r.loop_m < opts.evidence.unresolved_loop_m)) continue;
      candidates.push_back({s, r});
    }
    std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
      return a.description.voxels < b.description.voxels;
    });
    stats.candidate_sites += static_cast<std::int64_t>(candidates.size());
    for (Candidate& c : candidates) {
      if (!searching()) break;
      if (judge && !site_allowed(grid, sites[c.site], filled, opts.evidence, opts.weak_evidence, unresolved)) continue;
      const int change = try_apply(grid, sites[c.site]);
      if (change == 0) {
        const auto o = grid.offset();
        const Box& b = c.description.box;
        failed.push_back({b.x0 - o[0], b.x1 - o[0], b.y0 - o[1], b.y1 - o[1], b.z0 - o[2], b.z1 - o[2]});
        continue;
      }
      genus += change;
      c.description.genus_change = change;
      c.description.allowed = true;
      stats.flipped_voxels += c.description.voxels;
      (c.description.repair == Repair::kFill ? stats.removed_by_fill : stats.removed_by_cut) += -change;
      stats.applied.push_back(c.description);
      changed.insert(changed.end(), sites[c.site].voxels.begin(), sites[c.site].voxels.end());
    }
  };
  // First search: only flippable voxels grow and thin (or make the sweep's
  // cross-sections), so every site respects the evidence, even where it must
  // go round voxels that may not flip.
  if (searching()) apply_sites(find_candidates(), false);
  if (opts.progress) opts.progress("handles", 0.6);
  // Second search, around the first search's failures, over every voxel
  // there, keeping only the sites that the evidence allows. Thinning among
  // anchors (voxels that may not flip) can stop short of the narrowest
  // place and leave a site that removes nothing, where a free search finds a
  // plug of a voxel or two (a handle of one SEEN voxel beside such a
  // failure). Searching every voxel of the grid instead would double the
  // stage's time and find no further handle (docs/evidence/handles.md).
  // Every voxel in the boxes takes part, and only there: the rest was
  // searched already.
  if (opts.second_search && !failed.empty() && searching()) {
    for (std::size_t i : changed)
      grid.set(i, static_cast<std::uint8_t>(grid.is_inside(i) ? grid[i] | kOrigInside : grid[i] & ~kOrigInside));
    grid.transform_flags([](std::uint64_t w) { return w & ~kFlippableBits; });
    const int grow = radius + 1;
    for (const Box& b : failed)
      for (int z = std::max(1, b.z0 - grow); z <= std::min(grid.nz() - 2, b.z1 + grow); ++z)
        for (int y = std::max(1, b.y0 - grow); y <= std::min(grid.ny() - 2, b.y1 + grow); ++y) {
          const std::size_t base = grid.index(0, y, z);
          for (int x = std::max(1, b.x0 - grow); x <= std::min(grid.nx() - 2, b.x1 + grow); ++x)
            grid.add(base + x, kFlippable);
        }
    apply_sites(find_candidates(), true);
  }
  // Third search: handles narrower than the scans could resolve
  // (EvidenceRule::unresolved_loop_m), among the voxels that were SEEN or
  // UNSEEN before the cut. Both searches above grow only through flippable
  // voxels (or near their failures), so a tunnel through a thin sheet of
  // SEEN voxels that the rule holds, a loop of a voxel or two at fine voxels
  // where the field is noisier than a quarter voxel, is never found by
  // them. The growth reaches only as far as such a tunnel is wide, so this
  // costs a fraction of the first search.
  const double unresolved_m = opts.evidence.unresolved_loop_m;
  if (unresolved_m > 0 && searching()) {
    for (std::size_t i : changed)
      grid.set(i, static_cast<std::uint8_t>(grid.is_inside(i) ? grid[i] | kOrigInside : grid[i] & ~kOrigInside));
    // Free: the evidence bits (6, 7) hold UNSEEN (1) or SEEN (2), i.e. they
    // differ; EMPTY (0) and beyond the volume (3) are held.
    static_assert(static_cast<int>(volume::State::kUnseen) == 1 && static_cast<int>(volume::State::kSeen) == 2 &&
                  detail::kEvidenceShift == 6 && detail::kBeyond == 3 && kFlippable == 4);
    grid.transform_flags([](std::uint64_t w) {
      const std::uint64_t free = ((w >> 7) ^ (w >> 6)) & detail::kEveryByte;
      return (w & ~kFlippableBits) | (free << 2);
    });
    const int small_radius =
        std::clamp(static_cast<int>(std::ceil(unresolved_m / std::numbers::pi / 2 / h)) + 1, 2, radius);
    std::vector<Site> sites = all_sites(grid, small_radius, opts.allow_fill, opts.allow_cut);
    apply_sites(sites, true, true);
  }
  stats.after = detail::topology_of(grid);
  write_back(grid, std::move(changed), filled);
  stats.search_radius_voxels = radius;
  if (opts.explain_kept && stats.after.genus > 0) explain_kept(filled, before_cut, opts, radius, stats);
  if (opts.progress) opts.progress("handles", 1.0);
  return stats;
}

}  // namespace

HandleRemovalStats remove_handles(volume::Volume& filled, const volume::Volume* before_cut,
                                  const HandleRemovalOptions& opts) {
  validate(opts);
  tbb::task_arena arena(arena_threads(opts.threads));
  return arena.execute([&] { return remove(filled, before_cut, opts); });
}

int search_radius_for(double max_loop_m, double voxel_size_m) {
  // A plug of loop length L spans a tunnel about L / pi wide: the growth
  // must reach half of that from either wall.
  return std::clamp(static_cast<int>(std::ceil(max_loop_m / std::numbers::pi / 2 / voxel_size_m)) + 1, 2, 32);
}

std::string_view name(KeptReason reason) {
  switch (reason) {
    case KeptReason::kForbidden: return "forbidden voxels";
    case KeptReason::kLoopTooLong: return "loop too long";
    case KeptReason::kTargetReached: return "target reached";
    case KeptReason::kNoRepair: return "no repair alone";
  }
  return "?";
}

}  // namespace holefill::handles
