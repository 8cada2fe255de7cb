// The working grid in blocks, its components by runs, and its genus from
// the Euler characteristic of the outside.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "handles/detail/solid_grid.h"
#include "mesh/mesh.h"

namespace holefill::handles::detail {
namespace {

using volume::Side;

volume::State state_of(Side side) {
  switch (side) {
    case Side::kEmpty: return volume::State::kEmpty;
    case Side::kUnseen: return volume::State::kUnseen;
    case Side::kFront:
    case Side::kBehind: return volume::State::kSeen;
  }
  return volume::State::kEmpty;
}

// Where the run of `runs` holding voxel x ends (`runs` in order, `at` the
// run last seen, moved on to x's); a line without runs (no such volume)
// never ends before `width`.
int run_end(const std::vector<volume::SideRun>& runs, std::size_t& at, int x, int width) {
  if (runs.empty()) return width;
  while (at + 1 < runs.size() && runs[at + 1].begin <= x) ++at;
  return at + 1 < runs.size() ? runs[at + 1].begin : width;
}

}  // namespace

bool evidence_allows(const EvidenceRule& rule, const volume::Element& now, volume::State was, bool weak) {
  switch (was) {
    case volume::State::kUnseen: return rule.flip_unseen;
    case volume::State::kEmpty: return rule.flip_empty || (weak && rule.flip_weak_empty);
    case volume::State::kSeen:
      return now.weight() < rule.weak_seen_weight || std::abs(now.distance_voxels()) < rule.ambiguous_seen_voxels ||
             (weak && rule.flip_disputed_seen);
  }
  return false;  // beyond the volume
}

SolidGrid::SolidGrid(const volume::Volume& filled, const volume::Volume* before_cut, const EvidenceRule& rule,
                     int border, const volume::Volume* weak_evidence) {
  const Dims d = filled.dims();
  if (before_cut && before_cut->dims() != d)
    throw InputError("handles: the volume before the cut has other dimensions than the filled one");
  if (weak_evidence && weak_evidence->dims() != d)
    throw InputError("handles: the weak-evidence volume has other dimensions than the filled one");
  if (!rule.flip_weak_empty && !rule.flip_disputed_seen) weak_evidence = nullptr;
  // One line's decoding: the states, and the elements of its SEEN voxels
  // only (the other states say everything the grid needs).
  struct LineScratch {
    explicit LineScratch(int n) : states(n), seen(n) {}
    std::vector<volume::State> states;
    std::vector<volume::Element> seen;
    std::vector<std::array<int, 2>> seen_spans;
    std::vector<volume::SideRun> now, was, weak_runs;
    bool is_inside(int x) const {
      return states[x] == volume::State::kUnseen ||
             (states[x] == volume::State::kSeen && element_is_inside(seen[static_cast<std::size_t>(x)]));
    }
  };
  const auto unite = [](const Box& a, const Box& b) {
    return Box{std::min(a.x0, b.x0), std::max(a.x1, b.x1), std::min(a.y0, b.y0),
               std::max(a.y1, b.y1), std::min(a.z0, b.z0), std::max(a.z1, b.z1)};
  };
  const Box none{d.x, -1, d.y, -1, d.z, -1};
  Box inside_box = tbb::parallel_reduce(
      tbb::blocked_range<int>(0, d.z), none,
      [&](const tbb::blocked_range<int>& zs, Box box) {
        LineScratch line(d.x);
        for (int z = zs.begin(); z < zs.end(); ++z)
          for (int y = 0; y < d.y; ++y) {
            volume::Element constant;
            if (filled.line_is_constant(y, z, &constant) && !element_is_inside(constant)) continue;
            filled.encoded_line(y, z).decode_seen(line.states, line.seen, line.seen_spans);
            int first = 0, last = d.x - 1;
            while (first < d.x && !line.is_inside(first)) ++first;
            if (first == d.x) continue;
            while (!line.is_inside(last)) --last;
            box = unite(box, Box{first, last, y, y, z, z});
          }
        return box;
      },
      unite);
  if (inside_box.is_empty()) inside_box = {0, 0, 0, 0, 0, 0};
  offset_ = {inside_box.x0 - border, inside_box.y0 - border, inside_box.z0 - border};
  nx_ = inside_box.x1 - inside_box.x0 + 1 + 2 * border;
  ny_ = inside_box.y1 - inside_box.y0 + 1 + 2 * border;
  nz_ = inside_box.z1 - inside_box.z0 + 1 + 2 * border;
  const auto bits_for = [](int n) {
    return std::max(kBlockShift, static_cast<int>(std::bit_width(static_cast<unsigned>(n - 1))));
  };
  y_shift_ = bits_for(nx_);
  z_shift_ = y_shift_ + bits_for(ny_);
  x_mask_ = (std::size_t{1} << y_shift_) - 1;
  y_mask_ = (std::size_t{1} << (z_shift_ - y_shift_)) - 1;
  y_block_shift_ = y_shift_ + kBlockShift;
  z_block_shift_ = z_shift_ + kBlockShift;
  bx_mask_ = (std::size_t{1} << (y_shift_ - kBlockShift)) - 1;
  by_mask_ = (std::size_t{1} << (z_shift_ - y_shift_ - kBlockShift)) - 1;
  nbx_ = static_cast<std::size_t>(nx_ + 7) / 8;
  nby_ = static_cast<std::size_t>(ny_ + 7) / 8;
  const int layers = (nz_ + 7) / 8;
  blocks_.assign(nbx_ * nby_ * static_cast<std::size_t>(layers), nullptr);
  shared_ = std::make_unique_for_overwrite<std::uint8_t[]>(256 * kBlockVoxels);
  for (int v = 0; v < 256; ++v) std::memset(shared_.get() + v * kBlockVoxels, v, kBlockVoxels);
  owned_.resize(static_cast<std::size_t>(layers));
  for (int b = 0; b < 27; ++b)
    offsets_[b] = static_cast<std::ptrdiff_t>(index(1 + b % 3, 1 + b / 3 % 3, 1 + b / 9)) -
                  static_cast<std::ptrdiff_t>(index(2, 2, 2));

  // The flags of a voxel that is not SEEN, by its state now, its state
  // before the cut and its weak mark (SEEN voxels need their element).
  auto flags_of = [&](const volume::Element& now, volume::State was, bool weak) {
    std::uint8_t f = static_cast<std::uint8_t>(static_cast<unsigned>(was) << kEvidenceShift);
    if (element_is_inside(now)) f |= kInside | kOrigInside;
    if (evidence_allows(rule, now, was, weak)) f |= kFlippable;
    return f;
  };
  std::array<std::array<std::array<std::uint8_t, 2>, 3>, 2> unseen_or_empty{};  // [now is UNSEEN][was][weak]
  for (int u = 0; u < 2; ++u)
    for (int was = 0; was < 3; ++was)
      for (int weak = 0; weak < 2; ++weak)
        unseen_or_empty[u][was][weak] =
            flags_of(u ? volume::Element::unseen() : volume::Element::empty(), static_cast<volume::State>(was), weak);

  // A SEEN voxel's flags from two tables made by flags_of itself. The
  // rule lets a SEEN voxel flip when its weight is weak, or its distance
  // ambiguous, or (weak mark) the scans disagree: an OR. by_distance holds
  // the flags of each distance at the heaviest weight, weak_weight the
  // verdict of each weight at the farthest distance; their OR is the
  // rule's, since a weight that is weak at the heaviest is weak at every
  // weight, and so for the farthest distance.
  std::vector<std::uint8_t> by_distance(std::size_t{1} << 16), weak_weight(std::size_t{1} << 16);
  for (std::size_t q = 0; q < by_distance.size(); ++q) {
    volume::Element e = volume::Element::empty();
    e.state = volume::State::kSeen;
    e.weight_q = std::numeric_limits<std::uint16_t>::max();
    e.distance_q = static_cast<std::int16_t>(static_cast<std::uint16_t>(q));
    by_distance[q] = flags_of(e, volume::State::kSeen, false);
    e.distance_q = std::numeric_limits<std::int16_t>::min();
    e.weight_q = static_cast<std::uint16_t>(q);
    weak_weight[q] = flags_of(e, volume::State::kSeen, false) & kFlippable;
  }
  const std::uint8_t disputed = rule.flip_disputed_seen ? kFlippable : 0;
  auto seen_flags = [&](const volume::Element& e, bool weak) {
    return static_cast<std::uint8_t>(by_distance[static_cast<std::uint16_t>(e.distance_q)] | weak_weight[e.weight_q] |
                                     (weak ? disputed : 0));
  };
  const std::uint8_t beyond = std::uint8_t(kBeyond << kEvidenceShift);
  const int x_lo = std::max(0, offset_[0]), x_hi = std::min(d.x - 1, offset_[0] + nx_ - 1);
  // Eight planes at a time (a layer of blocks) into a dense scratch, whose
  // blocks are then shared or stored: layers are independent.
  const int row_bytes = (nx_ + 7) / 8 * 8, rows = (ny_ + 7) / 8 * 8;
  tbb::parallel_for(0, layers, [&](int layer) {
    LineScratch line(d.x);
    std::vector<std::uint8_t> planes(std::size_t{8} * rows * row_bytes, beyond);
    for (int gz = 8 * layer; gz < std::min(nz_, 8 * layer + 8); ++gz) {
      const int z = gz + offset_[2];
      for (int gy = 0; gy < ny_; ++gy) {
        const int y = gy + offset_[1];
        std::uint8_t* row = planes.data() + (std::size_t(gz - 8 * layer) * rows + gy) * row_bytes;
        if (z < 0 || z >= d.z || y < 0 || y >= d.y || x_lo > x_hi) {
          std::memset(row, beyond, static_cast<std::size_t>(nx_));
          continue;
        }
        std::memset(row, beyond, static_cast<std::size_t>(x_lo - offset_[0]));
        std::memset(row + (x_hi + 1 - offset_[0]), beyond, static_cast<std::size_t>(offset_[0] + nx_ - 1 - x_hi));
        const int row_x = offset_[0];  // volume x of row[0]
        // Constant lines (most of them, away from the surface) in one fill.
        volume::Element now, was, weak_line = volume::Element::empty();
        const bool weak_constant = !weak_evidence || weak_evidence->line_is_constant(y, z, &weak_line);
        if (weak_constant && weak_line.state == volume::State::kEmpty && filled.line_is_constant(y, z, &now) &&
            (before_cut ? before_cut->line_is_constant(y, z, &was) : (was = now, true))) {
          // The cut never changes SEEN voxels: their evidence is their own.
          const volume::State was_state = now.state == volume::State::kSeen ? now.state : was.state;
          std::memset(row + (x_lo - row_x), flags_of(now, was_state, false), static_cast<std::size_t>(x_hi - x_lo + 1));
          continue;
        }
        // The line in pieces where none of the three changes state: the
        // pieces not SEEN now are one fill each, SEEN voxels need their
        // element.
        line.now.clear();
        line.was.clear();
        line.weak_runs.clear();
        filled.encoded_line(y, z).side_runs(line.now);
        if (before_cut) before_cut->encoded_line(y, z).side_runs(line.was);
        if (weak_evidence) weak_evidence->encoded_line(y, z).side_runs(line.weak_runs);
        bool has_seen = false;
        for (const volume::SideRun& r : line.now) has_seen |= r.side == Side::kFront || r.side == Side::kBehind;
        if (has_seen) filled.encoded_line(y, z).decode_seen(line.states, line.seen, line.seen_spans);
        std::size_t in = 0, iw = 0, ik = 0;
        for (int x = x_lo; x <= x_hi;) {
          const int end = std::min({run_end(line.now, in, x, d.x), run_end(line.was, iw, x, d.x),
                                    run_end(line.weak_runs, ik, x, d.x), x_hi + 1});
          const Side now_side = line.now[in].side;
          const bool weak = weak_evidence && line.weak_runs[ik].side == Side::kUnseen;
          if (now_side == Side::kFront || now_side == Side::kBehind) {
            for (int v = x; v < end; ++v) row[v - row_x] = seen_flags(line.seen[static_cast<std::size_t>(v)], weak);
          } else {
            const volume::State now_state = state_of(now_side);
            const volume::State was_state = before_cut ? state_of(line.was[iw].side) : now_state;
            std::memset(row + (x - row_x),
                        unseen_or_empty[now_state == volume::State::kUnseen][static_cast<int>(was_state)][weak],
                        static_cast<std::size_t>(end - x));
          }
          x = end;
        }
      }
    }
    store_layer(layer, planes, row_bytes, rows);
  });
}

void SolidGrid::store_layer(int layer, const std::vector<std::uint8_t>& planes, int row_bytes, int rows) {
  const std::size_t plane = std::size_t(rows) * row_bytes;
  auto voxel_at = [&](int bx, int by, std::size_t k) {  // k: z, y, x within the block
    return planes.data() + (k >> 6) * plane + (std::size_t(8 * by) + (k >> 3 & 7)) * row_bytes + 8 * bx;
  };
  auto uniform = [&](int bx, int by) {
    const std::uint8_t* first = voxel_at(bx, by, 0);
    const std::uint64_t all = kEveryByte * first[0];
    for (std::size_t k = 0; k < kBlockVoxels; k += 8) {
      std::uint64_t w;
      std::memcpy(&w, voxel_at(bx, by, k), 8);
      if (w != all) return false;
    }
    return true;
  };
  const std::size_t layer_blocks = nbx_ * nby_, first_block = std::size_t(layer) * layer_blocks;
  std::size_t own = 0;
  for (std::size_t b = 0; b < layer_blocks; ++b) {
    const int bx = static_cast<int>(b % nbx_), by = static_cast<int>(b / nbx_);
    std::uint8_t*& block = blocks_[first_block + b];
    if (uniform(bx, by))
      block = shared(*voxel_at(bx, by, 0));
    else
      ++own;  // given storage below
  }
  if (own == 0) return;
  owned_[static_cast<std::size_t>(layer)] = std::make_unique_for_overwrite<std::uint8_t[]>(own * kBlockVoxels);
  std::uint8_t* next = owned_[static_cast<std::size_t>(layer)].get();
  for (std::size_t b = 0; b < layer_blocks; ++b) {
    std::uint8_t*& block = blocks_[first_block + b];
    if (block) continue;
    const int bx = static_cast<int>(b % nbx_), by = static_cast<int>(b / nbx_);
    for (std::size_t k = 0; k < kBlockVoxels; k += 8) std::memcpy(next + k, voxel_at(bx, by, k), 8);
    block = next;
    next += kBlockVoxels;
  }
  owned_blocks_ += own;
}

std::uint8_t* SolidGrid::own_block(std::size_t b) {
  if (chunk_left_ == 0) {
    constexpr std::size_t kChunkBlocks = 256;
    owned_.push_back(std::make_unique_for_overwrite<std::uint8_t[]>(kChunkBlocks * kBlockVoxels));
    chunk_next_ = owned_.back().get();
    chunk_left_ = kChunkBlocks;
  }
  std::uint8_t* block = chunk_next_;
  chunk_next_ += kBlockVoxels;
  --chunk_left_;
  std::memcpy(block, blocks_[b], kBlockVoxels);
  blocks_[b] = block;
  ++owned_blocks_;
  return block;
}

void SolidGrid::read_row(int y, int z, std::uint8_t* out, int x0, int x1) const {
  const Row r = row(y, z);
  int x = x0;
  for (; x < x1 && (x & 7) != 0; ++x) out[x] = r[x];
  for (; x + 8 <= x1; x += 8) {
    const std::uint64_t w = r.word(x);
    std::memcpy(out + x, &w, 8);
  }
  for (; x < x1; ++x) out[x] = r[x];
}

Components label_components(const SolidGrid& grid, bool inside) {
  Components out;
  std::vector<std::size_t> row_first(static_cast<std::size_t>(grid.ny()) * grid.nz() + 1, 0);
  // The runs of each z plane, found in parallel and joined in scan order.
  std::vector<std::vector<Components::Run>> plane_runs(static_cast<std::size_t>(grid.nz()));
  tbb::parallel_for(0, grid.nz(), [&](int z) {
    std::vector<Components::Run>& runs = plane_runs[static_cast<std::size_t>(z)];
    for (int y = 0; y < grid.ny(); ++y) {
      const SolidGrid::Row row = grid.row(y, z);
      // Runs are long: step 8 voxels at a time while a word's inside bits
      // all agree.
      const int n = grid.nx();
      int x = 0;
      auto skip_while = [&](bool value) {
        const std::uint64_t all = value ? kInsideBits : 0;
        while (x < n && (x & 7) != 0 && bool(row[x] & kInside) == value) ++x;
        while (x + 8 <= n && (x & 7) == 0 && (row.word(x) & kInsideBits) == all) x += 8;
        while (x < n && bool(row[x] & kInside) == value) ++x;
      };
      while (x < n) {
        skip_while(!inside);
        if (x >= n) break;
        const int start = x;
        skip_while(inside);
        runs.push_back({start, x - 1, y, z, 0});
      }
    }
  });
  std::size_t total = 0;
  for (const auto& runs : plane_runs) total += runs.size();
  out.runs.reserve(total);
  for (const auto& runs : plane_runs) {
    for (const Components::Run& run : runs) {
      const std::size_t row = std::size_t(run.y) + std::size_t(grid.ny()) * run.z;
      ++row_first[row + 1];
    }
    out.runs.insert(out.runs.end(), runs.begin(), runs.end());
  }
  plane_runs = {};
  for (std::size_t r = 1; r < row_first.size(); ++r) row_first[r] += row_first[r - 1];
  DisjointSets sets;
  for (std::size_t r = 0; r < out.runs.size(); ++r) sets.add();
  // Rows earlier in scan order that can touch row (y, z), with how far in x
  // a touching run may end: 6-connectivity needs the two face neighbour
  // rows and overlap; 18-connectivity also the diagonal rows (overlap) and
  // a step of one in x toward the face neighbour rows.
  struct Earlier {
    int dy, dz, reach;
  };
  const std::vector<Earlier> earlier = inside ? std::vector<Earlier>{{-1, 0, 0}, {0, -1, 0}}
                                              : std::vector<Earlier>{{-1, 0, 1}, {0, -1, 1}, {-1, -1, 0}, {1, -1, 0}};
  for (std::size_t r = 0; r < out.runs.size(); ++r) {
    const Components::Run& run = out.runs[r];
    for (const auto& [dy, dz, reach] : earlier) {
      const int y = run.y + dy, z = run.z + dz;
      if (y < 0 || y >= grid.ny() || z < 0) continue;
      const std::size_t row = std::size_t(y) + std::size_t(grid.ny()) * z;
      for (std::size_t o = row_first[row]; o < row_first[row + 1]; ++o) {
        const Components::Run& other = out.runs[o];
        if (other.x0 > run.x1 + reach) break;
        if (other.x1 + reach >= run.x0) sets.unite(static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(o));
      }
    }
  }
  std::vector<std::uint32_t> label(out.runs.size(), UINT32_MAX);
  for (std::size_t r = 0; r < out.runs.size(); ++r) {
    const std::uint32_t root = sets.find(static_cast<std::uint32_t>(r));
    if (label[root] == UINT32_MAX) {
      label[root] = static_cast<std::uint32_t>(out.voxels.size());
      out.voxels.push_back(0);
      out.on_border.push_back(0);
    }
    Components::Run& run = out.runs[r];
    run.component = label[root];
    out.voxels[run.component] += run.x1 - run.x0 + 1;
    if (run.x0 == 0 || run.x1 == grid.nx() - 1 || run.y == 0 || run.y == grid.ny() - 1 || run.z == 0 ||
        run.z == grid.nz() - 1)
      out.on_border[run.component] = 1;
  }
  return out;
}

SolidTopology topology_of(const SolidGrid& grid) { return topology_of(grid, label_components(grid, true)); }

SolidTopology topology_of(const SolidGrid& grid, const Components& solid) {
  // chi of the mesh, cube by cube from the marching-cubes table; only cubes
  // with an inside corner contribute, so only rows near inside runs are
  // visited.
  const auto& table = mesh::cube_euler_x4();
  const std::size_t rows = static_cast<std::size_t>(grid.ny()) * grid.nz();
  std::vector<int> row_lo(rows, INT32_MAX), row_hi(rows, -1);
  for (const Components::Run& run : solid.runs) {
    const std::size_t r = std::size_t(run.y) + std::size_t(grid.ny()) * run.z;
    row_lo[r] = std::min(row_lo[r], run.x0);
    row_hi[r] = std::max(row_hi[r], run.x1);
  }
  const std::int64_t chi_x4 = tbb::parallel_reduce(
      tbb::blocked_range<int>(0, std::max(0, grid.nz() - 1)), std::int64_t{0},
      [&](const tbb::blocked_range<int>& zs, std::int64_t chi_x4) {
        std::array<std::vector<std::uint8_t>, 4> rows_flags;
        for (auto& r : rows_flags) r.resize(static_cast<std::size_t>(grid.nx()));
        for (int z = zs.begin(); z < zs.end(); ++z)
          for (int y = 0; y + 1 < grid.ny(); ++y) {
            int lo = INT32_MAX, hi = -1;
            for (int k = 0; k < 4; ++k) {
              const std::size_t r = std::size_t(y + (k & 1)) + std::size_t(grid.ny()) * (z + (k >> 1));
              lo = std::min(lo, row_lo[r]);
              hi = std::max(hi, row_hi[r]);
            }
            if (hi < 0) continue;
            // The four rows' flags over the cubes visited and the words read.
            const int x0 = std::max(0, lo - 1), x1 = std::min(grid.nx(), hi + 10);
            std::array<const std::uint8_t*, 4> row{};
            for (int k = 0; k < 4; ++k) {
              grid.read_row(y + (k & 1), z + (k >> 1), rows_flags[k].data(), x0, x1);
              row[k] = rows_flags[k].data();
            }
            for (int x = x0; x <= hi && x + 1 < grid.nx(); ++x) {
              // Eight cubes at once that are all inside contribute nothing.
              if (x + 9 < x1) {
                bool uniform = true;
                for (int k = 0; k < 4 && uniform; ++k) {
                  std::uint64_t a, b;
                  std::memcpy(&a, row[k] + x, 8);
                  std::memcpy(&b, row[k] + x + 1, 8);
                  uniform = (a & kInsideBits) == kInsideBits && (b & kInsideBits) == kInsideBits;
                }
                if (uniform) {
                  x += 7;
                  continue;
                }
              }
              int mask = 0;
              for (int k = 0; k < 4; ++k) {
                mask |= (row[k][x] & kInside) << (2 * k);
                mask |= (row[k][x + 1] & kInside) << (2 * k + 1);
              }
              chi_x4 += table[mask];
            }
          }
        return chi_x4;
      },
      std::plus<>());
  const Components outside = label_components(grid, false);
  SolidTopology t;
  t.components = static_cast<std::int64_t>(solid.voxels.size());
  for (std::uint8_t b : outside.on_border) t.cavities += b ? 0 : 1;
  for (std::int64_t v : solid.voxels) t.largest_voxels = std::max(t.largest_voxels, v);
  t.genus = t.components + t.cavities - chi_x4 / 8;
  return t;
}

}  // namespace holefill::handles::detail
