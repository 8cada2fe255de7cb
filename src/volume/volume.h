#pragma once
// holefill::volume: the three-state run-length-encoded volume of DESIGN.md.
//
// Every voxel is EMPTY (carved along a line of sight), UNSEEN (never
// observed) or SEEN (within the ramp of an observed surface: a signed
// distance, a weight and a normal). Scanlines run along x; each is a list of
// runs, either constant (one element for many voxels, a few bytes whatever
// the length) or varying (one element per voxel). Lines are independent, so
// different lines may be read and written from different threads at once.
//
// Frames: voxel index (i, j, k) has its centre at origin_m + voxel_size_m *
// (i, j, k) in world metres. Distances are in voxel units, positive outside
// (toward the scanner).
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "core/core.h"

namespace holefill::volume {

enum class State : std::uint8_t { kEmpty = 0, kUnseen = 1, kSeen = 2 };

// Quantisation of a stored element (8 bytes in all).
inline constexpr float kDistanceUnitsPerVoxel = 1024.0f;  // int16: +-32 voxels
inline constexpr float kWeightUnitsPerOne = 256.0f;        // uint16: 0 .. 255.996
inline constexpr float kNormalUnits = 127.0f;              // int8 per component

// One voxel as stored. Only SEEN voxels carry meaningful distance, weight
// and normal; EMPTY and UNSEEN elements have them zero. A zero normal means
// "no normal".
struct Element {
  State state = State::kUnseen;
  std::array<std::int8_t, 3> normal_q{0, 0, 0};
  std::int16_t distance_q = 0;
  std::uint16_t weight_q = 0;

  float distance_voxels() const { return distance_q / kDistanceUnitsPerVoxel; }
  float weight() const { return weight_q / kWeightUnitsPerOne; }
  Vec3f normal() const {
    return {normal_q[0] / kNormalUnits, normal_q[1] / kNormalUnits, normal_q[2] / kNormalUnits};
  }
  bool has_normal() const { return normal_q[0] != 0 || normal_q[1] != 0 || normal_q[2] != 0; }

  static Element empty() { return {State::kEmpty, {0, 0, 0}, 0, 0}; }
  static Element unseen() { return {State::kUnseen, {0, 0, 0}, 0, 0}; }
  // A SEEN element; distance is clamped to the storable range, weight to
  // [0, 255.99], the normal is normalized and quantised (zero stays zero).
  static Element seen(float distance_voxels, float weight, Vec3f normal);

  friend bool operator==(const Element&, const Element&) = default;
};
static_assert(sizeof(Element) == 8);

class Volume {
 public:
  // A volume of `dims` voxels, every voxel set to `fill`.
  Volume(Dims dims, double voxel_size_m, std::array<double, 3> origin_m,
         Element fill = Element::unseen());

  Dims dims() const { return dims_; }
  double voxel_size_m() const { return voxel_size_m_; }
  std::array<double, 3> origin_m() const { return origin_m_; }

  // Decodes line (y, z) into out[0 .. dims().x).
  void read_line(int y, int z, std::span<Element> out) const;
  // Replaces line (y, z) with the run-length encoding of in[0 .. dims().x).
  void write_line(int y, int z, std::span<const Element> in);
  // True if line (y, z) is a single constant run; then *value is its element.
  bool line_is_constant(int y, int z, Element* value) const;

  // Bytes held in memory by the encoded lines and their index.
  std::size_t memory_bytes() const;

 private:
  // The volume module's implementation decides the representation; see
  // volume.cpp.
  struct Line;
  Dims dims_;
  double voxel_size_m_;
  std::array<double, 3> origin_m_;
  std::vector<std::vector<std::uint8_t>> lines_;  // one encoded line per (y, z)
};

// Counts of a volume, for `holefill info` and tests.
struct VolumeStats {
  std::int64_t empty = 0, unseen = 0, seen = 0;  // voxels by state
  std::int64_t runs = 0;                         // runs over all lines
  std::size_t memory_bytes = 0;                  // as Volume::memory_bytes()
};
VolumeStats volume_stats(const Volume& volume);

// The native .hfv file (documented in docs/hfv-format.md): read_volume
// throws InputError naming the file and the place for damaged, truncated or
// foreign files, IoError if it cannot be read; write_volume is atomic.
Volume read_volume(const std::filesystem::path& path);
void write_volume(const Volume& volume, const std::filesystem::path& path);

}  // namespace holefill::volume
