#pragma once
// holefill::merge: volumetric merging of aligned range scans into the
// three-state volume (Curless & Levoy 1996, VRIP), with space carving.
#include <array>
#include <optional>
#include <span>

#include "core/core.h"
#include "scan/scan.h"
#include "volume/volume.h"

namespace holefill::merge {

struct MergeOptions {
  double voxel_size_m = 0.0005;       // voxel edge, metres (> 0)
  float ramp_voxels = 3.0f;           // half-width of the SEEN band along the line of sight, voxels [1, 16]
  bool carve = true;                  // mark voxels in front of observed surfaces EMPTY
  float margin_voxels = 4.0f;         // added around the scans' bounding box, voxels
  // World bounding box (min, max corners, metres); none = from the scans.
  std::optional<std::array<Vec3f, 2>> bounds_m;
  int threads = 0;                    // 0 = all cores
  ProgressFn progress;                // stage "merge"
};

// Merges the scans into a new volume. SEEN voxels hold the weighted mean
// signed distance along each scan's line of sight (voxel units, positive
// toward the scanner), the summed confidence weight and the weighted mean
// normal; voxels between a scanner and its observed surface beyond the ramp
// are EMPTY unless SEEN; the rest UNSEEN. Memory stays near the size of the
// RLE result (no dense grid of the whole box). InputError on bad options.
volume::Volume merge_scans(std::span<const scan::AlignedScan> scans, const MergeOptions& opts = {});

}  // namespace holefill::merge
