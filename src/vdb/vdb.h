#pragma once
// holefill::vdb: a volume as OpenVDB grids (.vdb), so that Houdini, Blender
// and every other OpenVDB tool can open it, and back. The grids (all with
// one transform, index (i, j, k) -> origin_m + voxel_size_m * (i, j, k)
// world metres, the centre of holefill's voxel (i, j, k)):
//
//   "surface"  FloatGrid, class level set: the signed distance of the SEEN
//              voxels in world metres, negative inside, positive outside
//              (holefill's sign, and OpenVDB's); active exactly at the SEEN
//              voxels (holefill's narrow band). Background: the half band
//              width, the largest |distance| rounded up to whole voxels (at
//              least 1), in metres; inactive voxels hold -background inside
//              and +background outside (tools::signedFloodFill).
//   "state"    Int32Grid: 0 EMPTY, 1 UNSEEN, 2 SEEN at every voxel of the
//              grid. Background: the most common state; the voxels of the
//              other states are active, uniform 8^3 blocks are tiles.
//              Metadata: "holefill_dims" (Vec3i, the grid's dims),
//              "holefill_voxel_size_m" (double) and "holefill_origin_m"
//              (Vec3d), as written, and "holefill_format" (int32, 1).
//   "weight"   FloatGrid: the weight of each SEEN voxel (active there), 0
//              elsewhere.
//   "normal"   Vec3SGrid, vector type covariant-normalize: the normal of each
//              SEEN voxel that has one (active there), (0, 0, 0) elsewhere;
//              written only if some voxel has a normal, as half floats
//              (holefill's 1/127 steps survive them exactly).
//
// The volume's evidence masks (volume::Evidence) are holefill's own and are
// not written: a volume read back from .vdb has none, and the handle stage
// then counts every carved voxel as strong evidence.
//
// docs/formats.md describes the grids, how to open them in Blender and
// Houdini, and the measured sizes and times against .hfv.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>

#include "volume/volume.h"

namespace holefill::vdb {

inline constexpr std::string_view kSurfaceGrid = "surface";
inline constexpr std::string_view kStateGrid = "state";
inline constexpr std::string_view kWeightGrid = "weight";
inline constexpr std::string_view kNormalGrid = "normal";
inline constexpr std::int32_t kFormat = 1;  // "holefill_format" of the grids above

// How OpenVDB compresses the grids' leaf values (inactive values of a leaf
// are always stored as a mask).
enum class Compression {
  kBlosc,  // Blosc (LZ4): OpenVDB's default, fast; Houdini and Blender read it
  kZip,    // zlib: a little smaller, slower to write
  kNone,
};

struct VdbOptions {
  Compression compression = Compression::kBlosc;
  // Store "surface" as 16-bit floats too (OpenVDB's "save float as half",
  // as "normal" always is). Distances then read back only to within 2^-11
  // of their value (at most 1/64 voxel, 16 of holefill's 1/1024-voxel
  // steps), so the round trip is no longer exact. Weights stay 32-bit.
  bool half_float = false;
};

// OpenVDB's scale maps refuse voxels smaller than this (a determinant below
// 3e-15 m^3), metres.
inline constexpr double kMinVoxelSizeM = 1.4422495703074085e-5;  // cbrt(3e-15)

// Writes `volume` as the grids above to `path`, atomically (a temporary
// file renamed over it; core's write_file_atomically, so an OutputBatch
// applies). The round trip through read_vdb gives the identical volume
// (unless half_float). InputError for a voxel below kMinVoxelSizeM, or
// from output_target for a path that may not be replaced; IoError if the
// file cannot be written.
void write_vdb(const volume::Volume& volume, const std::filesystem::path& path, const VdbOptions& options = {});

// The peak memory write_vdb is estimated to need on `volume`, bytes, before
// it allocates: the leaves of "surface", "weight" and "normal" (one per 8^3
// block holding a SEEN voxel) and of "state" (one per block holding a
// voxel not of the most common state), the internal nodes above them
// (once per thread until the threads' trees are merged) and a decoded line
// per thread. A 590 kB .hfv of 65536 x 256 x 256 SEEN voxels needs about
// 90 GB. O(runs + SEEN voxels); nothing is decoded.
std::uint64_t estimate_write_memory(const volume::Volume& volume);

struct VdbReadOptions {
  // Refused (ResourceError) when the file (read into memory first) with the
  // OpenVDB trees it holds (counted by the scan before they are read), or
  // the volume it describes (its line index plus 8 bytes per SEEN voxel: a
  // tiny file can describe a grid of 65536^3 voxels), would exceed this,
  // before they are allocated. 0 = no limit.
  std::uint64_t max_memory_bytes = 0;
};

// Reads a .vdb into a volume. With a "state" grid (as write_vdb writes):
// the dims from its "holefill_dims", voxel size and origin from its
// transform, the state of every voxel from its values, and for each SEEN
// voxel the distance from "surface" (which must be active there), the
// weight from "weight" (1 if there is no such grid) and the normal from
// "normal" (none if there is no such grid), each quantised as the volume
// stores it (docs/hfv-format.md).
//
// Without a "state" grid, a level set from another tool: the grid named
// "surface" if it is a FloatGrid, else the first FloatGrid of class level
// set. The volume spans its active voxels plus one voxel on every side;
// active voxels are SEEN with their distance (clamped to +-32 voxels),
// weight 1 and no normal; an inactive voxel is UNSEEN if its value is
// negative (inside: what a scanner never sees) and EMPTY otherwise.
//
// OpenVDB 10's reader trusts its input (a damaged chunk size overflows a heap
// buffer), so the file is read into memory and walked first by holefill's own
// scan, which checks every size and count OpenVDB will read of the float,
// int32 and vec3s trees it is given (src/vdb/detail/scan.h); grids of other
// types are never parsed. Memory: the file, its trees (at most about 65 times
// the file: nodes of no values) and the volume. InputError "FILE: ..." (with
// "byte N: " for what the scan finds) for a file that is not a VDB file, a
// damaged or truncated one, one OpenVDB refuses, a missing or mistyped grid
// ("grid \"state\" is a Tree_float_5_4_3, expected Int32Grid
// (Tree_int32_5_4_3)"), a transform that is not linear with a uniform scale
// and no rotation, grids with different transforms, missing or bad
// "holefill_dims", a grid unfit for a volume (volume::grid_problem's words),
// a state value other than 0, 1, 2, active voxels outside the dims, a SEEN
// voxel without an active distance, or a NaN value; IoError if it cannot be
// opened or read; ResourceError for max_memory_bytes.
volume::Volume read_vdb(const std::filesystem::path& path, const VdbReadOptions& options = {});
// The same from the bytes of a file in memory; `name` is used in messages
// only (where read_vdb names the path).
volume::Volume parse_vdb(std::span<const char> bytes, std::string_view name, const VdbReadOptions& options = {});

}  // namespace holefill::vdb
