#pragma once
// The dense working grid of the handle stage: one byte of flags per voxel
// over the box of the inside, grown by a border of outside voxels, so that
// neighbourhoods need no bounds checks. Internal to holefill::handles.
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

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

class SolidGrid {
 public:
  // The inside of `filled` (UNSEEN, SEEN with negative distance) over its
  // bounding box grown by `border` voxels, which may reach past the volume.
  // Evidence comes from `before_cut` (or `filled`) and `weak_evidence`;
  // kFlippable is set on the voxels that `rule` lets flip.
  SolidGrid(const volume::Volume& filled, const volume::Volume* before_cut, const EvidenceRule& rule, int border,
            const volume::Volume* weak_evidence = nullptr);

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int nz() const { return nz_; }
  std::uint8_t& operator[](std::size_t i) { return flags_[i]; }
  std::uint8_t operator[](std::size_t i) const { return flags_[i]; }
  const std::uint8_t* data() const { return flags_.get(); }
  std::size_t index(int x, int y, int z) const {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(nx_) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny_) * z);
  }
  std::array<int, 3> coords(std::size_t i) const {
    return {static_cast<int>(i % nx_), static_cast<int>(i / nx_ % ny_), static_cast<int>(i / (std::size_t(nx_) * ny_))};
  }
  // Volume voxel index of grid voxel (0, 0, 0).
  std::array<int, 3> offset() const { return offset_; }
  bool is_inside(std::size_t i) const { return flags_[i] & kInside; }
  bool on_border(std::size_t i) const {
    const auto [x, y, z] = coords(i);
    return x == 0 || y == 0 || z == 0 || x == nx_ - 1 || y == ny_ - 1 || z == nz_ - 1;
  }
  volume::State evidence(std::size_t i) const { return static_cast<volume::State>(flags_[i] >> kEvidenceShift); }
  // Index offsets of the 26 neighbours, by cube bit (entry 13 is 0).
  const std::array<std::ptrdiff_t, 27>& neighbour_offsets() const { return offsets_; }
  // The inside mask around voxel i, which must not be on the border.
  Cube cube(std::size_t i) const {
    Cube c = 0;
    for (int b = 0; b < 27; ++b) c |= Cube(flags_[i + offsets_[b]] & kInside) << b;
    return c;
  }

 private:
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::array<int, 3> offset_{};
  std::unique_ptr<std::uint8_t[]> flags_;
  std::array<std::ptrdiff_t, 27> offsets_{};
};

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
