#pragma once
// The working grid of the handle stage: one byte of flags per voxel over
// the box of the inside, grown by a border of outside voxels, so that
// neighbourhoods need no bounds checks. Internal to holefill::handles.
#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "handles/handles.h"

namespace holefill::handles::detail {

// Flag bits.
inline constexpr std::uint8_t kInside = 1;      // inside now
inline constexpr std::uint8_t kOrigInside = 2;  // inside as given
inline constexpr std::uint8_t kFlippable = 4;   // the evidence rule lets it flip
inline constexpr std::uint8_t kCandidate = 8;   // part of the current search
inline constexpr std::uint8_t kQueued = 16;
inline constexpr std::uint8_t kMark = 32;  // scratch of the thinning: tried once
// Bits 6-7: the voxel's state before the cut (volume::State), or kBeyond.
inline constexpr int kEvidenceShift = 6;
inline constexpr std::uint8_t kBeyond = 3;  // outside the volume
// Bit 0 of each byte of a 64-bit word, times a flag: that flag of 8 voxels
// at once.
inline constexpr std::uint64_t kEveryByte = 0x0101010101010101ull;
inline constexpr std::uint64_t kInsideBits = kEveryByte * kInside;
inline constexpr std::uint64_t kFlippableBits = kEveryByte * kFlippable;

// Inside is what extraction puts inside (a negative sample under VRIP's
// rule), so the grid's topology is the mesh's.
inline bool element_is_inside(const volume::Element& e) { return volume::inside_when_filled(e); }

// The evidence rule's verdict on one voxel: `now` as filled, `was` its state
// before the cut, `weak` whether the merge marked its evidence weak.
bool evidence_allows(const EvidenceRule& rule, const volume::Element& now, volume::State was, bool weak);

// The grid is stored in blocks of 8 x 8 x 8 voxels. A block whose voxels
// all hold the same flags (most of them: the deep inside, the outside far
// from the surface) is one shared read-only block of that value; a block is
// given storage of its own only when a write changes one of its voxels, so
// the grid's memory follows the surface rather than the box. Voxel indices
// are x + 2^a (y + 2^b z) for the smallest powers 2^a >= nx, 2^b >= ny:
// they sort as (z, y, x) do, a neighbour is a constant offset away, and
// index(0, y, z) + x is voxel (x, y, z).
class SolidGrid {
 public:
  // The inside of `filled` (UNSEEN, SEEN with negative distance) over its
  // bounding box grown by `border` voxels, which may reach past the volume.
  // Evidence comes from `before_cut` (or `filled`) and `weak_evidence`;
  // kFlippable is set on the voxels that `rule` lets flip.
  SolidGrid(const volume::Volume& filled, const volume::Volume* before_cut, const EvidenceRule& rule, int border,
            const volume::Volume* weak_evidence = nullptr);
  SolidGrid(const SolidGrid&) = delete;
  SolidGrid& operator=(const SolidGrid&) = delete;

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int nz() const { return nz_; }
  std::size_t index(int x, int y, int z) const {
    return static_cast<std::size_t>(x) | static_cast<std::size_t>(y) << y_shift_ |
           static_cast<std::size_t>(z) << z_shift_;
  }
  std::array<int, 3> coords(std::size_t i) const {
    return {static_cast<int>(i & x_mask_), static_cast<int>(i >> y_shift_ & y_mask_), static_cast<int>(i >> z_shift_)};
  }
  // Volume voxel index of grid voxel (0, 0, 0).
  std::array<int, 3> offset() const { return offset_; }

  // Voxel i's flags.
  std::uint8_t operator[](std::size_t i) const { return blocks_[block_of(i)][within_block(i)]; }
  // Sets voxel i's flags (storage for its block only if they change). From
  // one thread at a time.
  void set(std::size_t i, std::uint8_t flags) {
    update(i, [flags](std::uint8_t) { return flags; });
  }
  void add(std::size_t i, std::uint8_t bits) {
    update(i, [bits](std::uint8_t f) { return static_cast<std::uint8_t>(f | bits); });
  }
  void remove(std::size_t i, std::uint8_t bits) {
    update(i, [bits](std::uint8_t f) { return static_cast<std::uint8_t>(f & ~bits); });
  }
  void toggle(std::size_t i, std::uint8_t bits) {
    update(i, [bits](std::uint8_t f) { return static_cast<std::uint8_t>(f ^ bits); });
  }
  // Copies the flags of voxels x0 .. x1 - 1 of row (y, z) to out[x0 .. x1).
  void read_row(int y, int z, std::uint8_t* out) const { read_row(y, z, out, 0, nx_); }
  void read_row(int y, int z, std::uint8_t* out, int x0, int x1) const;
  // Fast reads along one row: its voxel x, and the eight from x when x is
  // a multiple of 8 (voxel x in the lowest byte).
  class Row {
   public:
    std::uint8_t operator[](int x) const { return blocks_[x >> kBlockShift][at_ + (x & 7)]; }
    std::uint64_t word(int x) const {
      std::uint64_t w;
      std::memcpy(&w, blocks_[x >> kBlockShift] + at_, 8);
      return w;
    }

   private:
    friend class SolidGrid;
    Row(std::uint8_t* const* blocks, std::size_t at) : blocks_(blocks), at_(at) {}
    std::uint8_t* const* blocks_;
    std::size_t at_;
  };
  Row row(int y, int z) const {
    const std::size_t base = index(0, y, z);
    return {blocks_.data() + block_of(base), within_block(base)};
  }
  // Every voxel's flags replaced by f(flags), eight voxels at a time: f
  // takes and returns a word of eight flag bytes and must treat each byte
  // alone. In parallel.
  template <class F>
  void transform_flags(F f);
  // How many blocks have storage of their own (512 bytes each).
  std::size_t own_blocks() const { return owned_blocks_; }

  bool is_inside(std::size_t i) const { return (*this)[i] & kInside; }
  bool on_border(std::size_t i) const {
    const auto [x, y, z] = coords(i);
    return x == 0 || y == 0 || z == 0 || x == nx_ - 1 || y == ny_ - 1 || z == nz_ - 1;
  }
  volume::State evidence(std::size_t i) const { return static_cast<volume::State>((*this)[i] >> kEvidenceShift); }
  // Index offsets of the 26 neighbours, by cube bit (entry 13 is 0).
  const std::array<std::ptrdiff_t, 27>& neighbour_offsets() const { return offsets_; }
  // The flags of the 27 voxels round voxel i (by cube bit; entry 13 is i),
  // which must not be on the border.
  std::array<std::uint8_t, 27> neighbourhood(std::size_t i) const {
    std::array<std::uint8_t, 27> flags;
    const std::size_t local = within_block(i);
    std::uint8_t* const* block = blocks_.data() + block_of(i);
    const std::array<std::size_t, 3> at{local & 7, local >> 3 & 7, local >> 6};
    // Local coordinates 1..6 on every axis: the 27 voxels share i's block.
    if (at[0] - 1 < 6 && at[1] - 1 < 6 && at[2] - 1 < 6) {
      const std::uint8_t* centre = *block + local;
      for (int b = 0; b < 27; ++b) flags[b] = centre[kLocalOffsets[b]];
      return flags;
    }
    // Per axis and step -1, 0, +1: the block's offset in the table (a
    // neighbour block where the step leaves i's) and the offset within it.
    const std::array<std::ptrdiff_t, 3> stride{1, static_cast<std::ptrdiff_t>(nbx_),
                                               static_cast<std::ptrdiff_t>(nbx_ * nby_)};
    std::array<std::array<std::ptrdiff_t, 3>, 3> step{}, within{};
    for (int axis = 0; axis < 3; ++axis)
      for (int d = 0; d < 3; ++d) {
        const auto v = static_cast<std::ptrdiff_t>(at[axis]) + d - 1;
        step[axis][d] = v < 0 ? -stride[axis] : v > 7 ? stride[axis] : 0;
        within[axis][d] = (v & 7) << (3 * axis);
      }
    for (int dz = 0; dz < 3; ++dz)
      for (int dy = 0; dy < 3; ++dy)
        for (int dx = 0; dx < 3; ++dx)
          flags[dx + 3 * dy + 9 * dz] =
              block[step[0][dx] + step[1][dy] + step[2][dz]][within[0][dx] + within[1][dy] + within[2][dz]];
    return flags;
  }
  // The inside mask around voxel i, which must not be on the border.
  Cube cube(std::size_t i) const { return inside_mask(neighbourhood(i)); }
  static Cube inside_mask(const std::array<std::uint8_t, 27>& flags) {
    Cube c = 0;
    for (int b = 0; b < 27; ++b) c |= Cube(flags[b] & kInside) << b;
    return c;
  }

 private:
  static constexpr int kBlockShift = 3;  // blocks of 8 voxels a side
  static constexpr std::size_t kBlockVoxels = std::size_t{1} << (3 * kBlockShift);
  // Offsets within a block of the 27 voxels round one, by cube bit.
  static constexpr std::array<std::ptrdiff_t, 27> kLocalOffsets = [] {
    std::array<std::ptrdiff_t, 27> o{};
    for (int b = 0; b < 27; ++b) o[b] = (b % 3 - 1) + 8 * (b / 3 % 3 - 1) + 64 * (b / 9 - 1);
    return o;
  }();

  // Block (x >> 3) + nbx ((y >> 3) + nby (z >> 3)).
  std::size_t block_of(std::size_t i) const {
    return (i >> 3 & bx_mask_) + nbx_ * ((i >> y_block_shift_ & by_mask_) + nby_ * (i >> z_block_shift_));
  }
  // (x & 7) + 8 (y & 7) + 64 (z & 7).
  std::size_t within_block(std::size_t i) const {
    return (i & 7) | (i >> (y_shift_ - 3) & 0x38) | (i >> (z_shift_ - 6) & 0x1c0);
  }
  bool is_shared(const std::uint8_t* block) const {
    return reinterpret_cast<std::uintptr_t>(block) - reinterpret_cast<std::uintptr_t>(shared_.get()) <
           256 * kBlockVoxels;
  }
  std::uint8_t* shared(std::uint8_t value) const { return shared_.get() + value * kBlockVoxels; }
  // Voxel i's flags replaced by f(flags), with one lookup of its block.
  template <class F>
  void update(std::size_t i, F f) {
    const std::size_t b = block_of(i);
    std::uint8_t* block = blocks_[b];
    const std::size_t at = within_block(i);
    const std::uint8_t flags = f(block[at]);
    if (block[at] == flags) return;
    if (is_shared(block)) block = own_block(b);
    block[at] = flags;
  }
  // Gives block b storage of its own, holding its flags. Not thread-safe.
  std::uint8_t* own_block(std::size_t b);
  // Shares or stores the blocks of layer `layer` (block z), from its eight
  // planes of `rows` rows of `row_bytes` flags.
  void store_layer(int layer, const std::vector<std::uint8_t>& planes, int row_bytes, int rows);

  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::array<int, 3> offset_{};
  int y_shift_ = 0, z_shift_ = 0;
  std::size_t x_mask_ = 0, y_mask_ = 0;
  int y_block_shift_ = 0, z_block_shift_ = 0;
  std::size_t bx_mask_ = 0, by_mask_ = 0;
  std::size_t nbx_ = 0, nby_ = 0;  // blocks along x and y
  // Per block (x fastest): its 512 bytes, z, y, x within it, x fastest;
  // either shared_ (value * 512 on) or storage of its own in owned_.
  std::vector<std::uint8_t*> blocks_;
  std::unique_ptr<std::uint8_t[]> shared_;  // 256 uniform blocks, one per value
  std::vector<std::unique_ptr<std::uint8_t[]>> owned_;
  std::atomic<std::size_t> owned_blocks_ = 0;
  std::uint8_t* chunk_next_ = nullptr;  // the last chunk's next free block
  std::size_t chunk_left_ = 0;
  std::array<std::ptrdiff_t, 27> offsets_{};
};

template <class F>
void SolidGrid::transform_flags(F f) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks_.size(), 1024), [&](const auto& range) {
    for (std::size_t b = range.begin(); b < range.end(); ++b) {
      std::uint8_t*& block = blocks_[b];
      if (is_shared(block)) {
        const auto value = static_cast<std::uint8_t>(f(kEveryByte * block[0]));
        block = shared(value);
        continue;
      }
      for (std::size_t at = 0; at < kBlockVoxels; at += 8) {
        std::uint64_t w;
        std::memcpy(&w, block + at, 8);
        w = f(w);
        std::memcpy(block + at, &w, 8);
      }
    }
  });
}

// Connected components of the inside (6-connected) or the outside
// (18-connected) of a grid, by runs along x.
struct Components {
  struct Run {
    int x0, x1, y, z;  // inclusive x range of row (y, z)
    std::uint32_t component;
  };
  std::vector<Run> runs;
  std::vector<std::int64_t> voxels;     // per component
  std::vector<std::uint8_t> on_border;  // per component: touches the grid's border
};
Components label_components(const SolidGrid& grid, bool inside);

// The topology of the grid's inside now; `solid` is label_components(grid,
// true) if the caller has it already.
SolidTopology topology_of(const SolidGrid& grid);
SolidTopology topology_of(const SolidGrid& grid, const Components& solid);

}  // namespace holefill::handles::detail
