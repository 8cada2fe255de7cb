#pragma once
// Internal to fill/: the phases of write_caps_to_volume (caps_volume.h),
// each callable on a small hand-made box. Not included from outside the
// module.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/core.h"
#include "fill/caps_volume.h"
#include "volume/volume.h"

namespace holefill::fill::detail {

// One cap: triangles with a moved vertex, joined through moved vertices.
struct Cap {
  std::vector<std::uint32_t> triangles;  // those with a moved vertex
  Box box;                               // their voxels, old and new positions, grown by the margin
  std::vector<std::uint32_t> nearby;     // every triangle whose box meets `box` (for distances)
};

// The caps of `capped`: its triangles with a vertex whose position differs
// from `cut_positions`, joined through such vertices, each with the box of
// its vertices' voxels (in `frame`'s grid, as cut and as shaped) grown by
// `margin` voxels. Boxes may reach beyond the grid; `nearby` is empty.
// Caps in the order of their first triangle, triangles ascending.
std::vector<Cap> find_caps(const Mesh& capped, std::span<const Vec3f> cut_positions, const volume::Volume& frame,
                           int margin);

// The caps' voxels, one cap's box held dense (x fastest), as the cut left
// them (old) and as the caps make them (new). side_after: 0 outside, 1
// inside for the voxels that may change, kKeeps for the rest.
struct CapVoxels {
  static constexpr std::uint8_t kKeeps = 2;
  Box box;
  std::vector<volume::Element> old_elements, new_elements;
  std::vector<std::uint8_t> side_after;

  int nx() const { return box.x1 - box.x0 + 1; }
  int ny() const { return box.y1 - box.y0 + 1; }
  int nz() const { return box.z1 - box.z0 + 1; }
  std::size_t count() const { return static_cast<std::size_t>(nx()) * ny() * nz(); }
  // Voxel (x, y, z)'s place in the box, x fastest.
  std::size_t index(int x, int y, int z) const;
};

// The change of side over `cap`'s box (non-empty, within `frame`'s grid),
// per voxel in CapVoxels order: the difference of the winding numbers of
// the cap as shaped (capped.positions) and as cut (cut_positions), counted
// as signed crossings along lines of x from -infinity; +1 a voxel the
// shaped cap puts inside, -1 one it puts outside, 0 unchanged, clamped to
// [-2, 2] (beyond +-1 the caps cross each other).
std::vector<std::int8_t> side_change(const Cap& cap, const Mesh& capped, std::span<const Vec3f> cut_positions,
                                     const volume::Volume& frame);

// The voxels the caps may change, as sides (CapVoxels::side_after) and
// the two elements (both as `filled` holds them now). A
// voxel may change where the fill decided it: UNSEEN in `before_cut` (read
// shifted by pad_low, the voxels added before it along each axis; voxels
// beyond it count as UNSEEN) or derived (SEEN of weight 0) in `filled`.
// Its side after is its side now plus `change`; where that is not 0 or 1
// it keeps its side, counted in stats.inconsistent_voxels.
CapVoxels read_fill_voxels(const volume::Volume& filled, const volume::Volume& before_cut, std::array<int, 3> pad_low,
                           const Box& box, std::span<const std::int8_t> change, CapsVolumeStats& stats);

// The padded grid of sides for the searches: the box grown by one voxel
// (kBeyondBox there), so that a neighbour is an index offset.
struct PaddedSides {
  static constexpr std::uint8_t kOutside = 0, kInside = 1, kBeyondBox = 2;
  int nx = 0, ny = 0, px = 0, py = 0;  // the box's sizes in x and y, and the padded ones
  std::vector<std::uint8_t> side;      // per padded voxel: kOutside, kInside or kBeyondBox
  std::vector<std::uint8_t> flipped;   // per padded voxel: changed side from old to new
  // The 6 face offsets, then the 20 others.
  std::array<std::ptrdiff_t, 26> offsets{};
  int face_count = 0;

  std::size_t padded(std::size_t k) const;    // box index -> padded index
  std::size_t unpadded(std::size_t p) const;  // padded index (within the box) -> box index
  // The neighbours each side connects to: inside the 6 face neighbours,
  // outside all 26.
  std::span<const std::ptrdiff_t> neighbours(bool inside) const;
};

// The sides of voxels.new_elements and whether each differs from its side
// in voxels.old_elements.
PaddedSides padded_sides(const CapVoxels& voxels);

// No new piece and no new cavity: each connected set of flipped voxels of
// one side (inside 6-connected, outside 26-connected) that touches no
// unflipped voxel of that side nor the box's faces gets its old element
// and side back (flipped stays set). Counted in stats.reverted_voxels.
void revert_new_pieces(PaddedSides& sides, CapVoxels& voxels, CapsVolumeStats& stats);

// Nor a piece cut off: a part of one side, enclosed in the box by the
// other, that holds an unflipped voxel loses the flipped voxels next to it
// (they get their old element and side back, flipped cleared), in rounds
// (8 at most) until none is left. Counted in stats.reverted_voxels.
void revert_cut_off_parts(PaddedSides& sides, CapVoxels& voxels, CapsVolumeStats& stats);

}  // namespace holefill::fill::detail
