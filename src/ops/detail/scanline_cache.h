#pragma once
// The scanline cache of thesis section 3.5, internal to holefill::ops.
//
// It holds the 3x3 block of scanlines around a centre line (y, z), (y + dy,
// z + dz) for dy, dz in {-1, 0, 1}, each decoded on first use into raw
// arrays (states only, or whole elements), and a separate write copy of the
// centre line (double buffering: reads always see the volume as it was
// before the sweep). Moving the centre to y + 1 shifts six slots (buffers
// are swapped, nothing is copied or decoded) and leaves the three of row
// y + 2 to be decoded when first asked for; moving to another z refreshes
// all nine. The write copy has a dirty bit: it is re-encoded only if a
// voxel was written. Sweeps only ever write the centre line (gather form),
// so one write copy is enough and slabs of z never write the same line.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "volume/volume.h"

namespace holefill::ops::detail {

class ScanlineCache {
 public:
  explicit ScanlineCache(const volume::Volume& volume);

  // Centres the block on (y, z), dropping everything cached (a full refresh).
  void centre_on(int y, int z);
  // Moves the centre to (y + 1, z). Precondition: the write copy was taken.
  void advance();
  int y() const { return y_; }
  int z() const { return z_; }

  // State mask of line (y + dy, z + dz), from its run headers only.
  std::uint8_t mask(int dy, int dz);
  // The decoded states / elements of line (y + dy, z + dz), dims.x long.
  std::span<const volume::State> states(int dy, int dz);
  std::span<const volume::Element> elements(int dy, int dz);
  // The states and the SEEN elements of line (y + dy, z + dz), with the
  // x-ranges of its SEEN runs (EncodedLine::decode_seen).
  struct SeenView {
    std::span<const volume::State> states;
    std::span<const volume::Element> elements;  // valid at SEEN voxels only
    std::span<const std::array<int, 2>> spans;  // [begin, end) of SEEN runs
  };
  SeenView seen(int dy, int dz);
  // Per-voxel scratch words of line (y + dy, z + dz) for a sweep's own use
  // (expand keeps each SEEN voxel's qualifying directions there). Call after
  // seen(dy, dz): every time the line is decoded afresh into its slot, the
  // words of its SEEN voxels are reset to kScratchUnset; other words are
  // unspecified. The words move with the line when the centre advances.
  static constexpr std::uint32_t kScratchUnset = 0xFFFFFFFFu;
  std::span<std::uint32_t> seen_scratch(int dy, int dz) { return slot(dy, dz).scratch; }

  // The write copy of the centre line: on the first call for a centre, a
  // copy of its old elements; marks the line dirty.
  std::span<volume::Element> write_copy();
  // If the centre was written, its encoding (and the dirty bit is cleared).
  std::optional<volume::EncodedLine> take_written();

  std::int64_t decodes() const { return decodes_; }
  std::int64_t encodes() const { return encodes_; }

 private:
  struct Slot {
    bool has_mask = false, has_states = false, has_elements = false, has_seen = false;
    std::uint8_t mask = 0;
    std::vector<volume::State> states;
    std::vector<volume::Element> elements;
    std::vector<std::array<int, 2>> seen_spans;
    std::vector<std::uint32_t> scratch;  // seen_scratch(): reset at SEEN voxels on each seen decode
    void drop() { has_mask = has_states = has_elements = has_seen = false; }
  };
  Slot& slot(int dy, int dz) { return slots_[dz + 1][dy + 1]; }
  const volume::EncodedLine& line(int dy, int dz) const { return volume_.encoded_line(y_ + dy, z_ + dz); }
  // Prefetches the encoded bytes of lines (y, z - 1 .. z + 1) that exist.
  void prefetch_row(int y) const;

  const volume::Volume& volume_;
  int y_ = 0, z_ = 0;
  Slot slots_[3][3];
  std::vector<volume::Element> write_;
  bool dirty_ = false;
  std::int64_t decodes_ = 0, encodes_ = 0;
};

}  // namespace holefill::ops::detail
