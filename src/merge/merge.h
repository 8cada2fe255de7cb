#pragma once
// holefill::merge: volumetric merging of aligned range scans into the
// three-state volume (Curless & Levoy 1996, VRIP), with space carving.
#include <array>
#include <optional>
#include <span>
#include <vector>

#include "core/core.h"
#include "scan/scan.h"
#include "volume/volume.h"

namespace holefill::merge {

// A merge's grid: `dims` voxels, voxel (0, 0, 0) centred at origin_m.
struct MergeGrid {
  Dims dims;
  std::array<double, 3> origin_m{};
  friend bool operator==(const MergeGrid&, const MergeGrid&) = default;
};

struct MergeOptions {
  double voxel_size_m = 0.0005;  // voxel edge, metres (> 0)
  float ramp_voxels = 3.0f;      // half-width of the SEEN band along the line of sight, voxels [1, 16]
  // Weights fall linearly to zero over the back half of the ramp (behind the
  // surface), as VRIP does, so that thin walls seen from both sides keep
  // their zero crossings; false = constant weight over the whole ramp.
  bool taper_back = true;
  // Scans' contributions from deeper than this behind their surface
  // (voxels, along the surface normal) are dropped where other scans saw the
  // voxel in front of a surface facing the other way (the normal sums of
  // the two groups point apart). Where a wall is thinner than the ramp,
  // each side's back ramp reaches through it into the free space that the
  // scans of the other side see; averaged in, it drags that side's zero
  // crossing outward and opens handles in the wall (docs/pipeline.md, "Thin
  // parts"). Shallower contributions, deep ones that no scan contradicts
  // (the inside of a thick part), and those of misregistered scans of the
  // same side (normals alike) are kept. 0 = keep everything (VRIP).
  float deep_back_voxels = 0.0f;
  bool carve = true;  // mark voxels in front of observed surfaces EMPTY
  // Carving only where a scan's surface extends at least this far (voxels,
  // in the scan's image plane) all round: conservative carving, so that the
  // ragged silhouettes of each scan do not carve ragged EMPTY fringes (each
  // fringe a possible handle of the UNSEEN-EMPTY boundary). [0, 8]
  float carve_margin_voxels = 0.0f;
  float margin_voxels = 4.0f;  // added around the scans' bounding box, voxels
  // World bounding box (min, max corners, metres); none = from the scans.
  std::optional<std::array<Vec3f, 2>> bounds_m{};
  // Weak evidence (merge_scans_with_evidence): an EMPTY voxel carved by
  // exactly one scan, and no farther than this beyond that scan's ramp
  // (voxels, >= 0), is only weak evidence of free space: one line of sight
  // grazing a surface, where misregistration carves tunnels into thin parts.
  float weak_carve_voxels = 2.0f;
  // ... and a SEEN voxel whose scans disagree about its side: |sum w d| <
  // this * sum w |d| (two scans of one surface, misregistered, each putting
  // the voxel on another side). [0, 1]; 0 = never.
  float disagreement_ratio = 0.5f;
  // The grid to merge into, as is; none = the one made from bounds_m or the
  // scans (merge_grid). A campaign merged in bricks gives every brick the
  // campaign's grid.
  std::optional<MergeGrid> grid{};
  // Only this box of the grid (voxel indices, inclusive, non-empty, inside
  // the grid) is merged, and the result is that box on a grid of its own
  // (origin at the box's first voxel). Each voxel of it is bit for bit what
  // the merge of the whole grid gives, from the scans given: all of them,
  // or those that scans_reaching finds for the box.
  std::optional<Box> region{};
  int threads = 0;  // 0 = all cores
  // Carve or skip whole runs of voxels that every scan's depth image puts
  // far in front of or far behind its surface (decided from a min-max
  // pyramid of the image), instead of voxel by voxel, and build each line
  // from those runs. The result is the same either way (tests check it);
  // false is the plain reference: every voxel of the line against every
  // scan, into dense lines, for tests and benchmarks.
  bool skip_far_runs = true;
  // Refused up front (ResourceError, before anything large is allocated)
  // when estimate_merge_memory's bytes exceed this; 0 = no limit.
  std::uint64_t max_memory_bytes = 0;
  ProgressFn progress{};  // stage "merge"
  // Called once, when every scan's depth image is rendered: from then on
  // the merge reads the scans no more, so a caller that owns them may free
  // them there (the merge's peak then holds the images without the scans).
  std::function<void()> images_rendered{};
};

// What a merge will allocate, estimated from the scans and the options
// without rendering or allocating anything large (O(scan vertices)).
struct MergeEstimate {
  Dims dims;                      // the grid merge_scans makes
  std::uint64_t image_bytes = 0;  // the depth images' windows, exact (or more, where one holds no surface)
  std::uint64_t index_bytes = 0;  // one encoded line per (y, z), exact
  std::uint64_t seen_voxels = 0;  // estimated: scan surface area x the band's thickness
  std::uint64_t bytes = 0;        // the whole merge: images + index + SEEN voxels (+ evidence lines)
};
// The bytes a merged volume of `dims` with `seen_voxels` SEEN voxels holds:
// its line index (and the evidence's, with_evidence) and its SEEN voxels.
std::uint64_t volume_bytes(Dims dims, std::uint64_t seen_voxels, bool with_evidence);

// The grid merge_scans makes for these scans and options (opts.grid if
// set). InputError as merge_scans. O(scan vertices).
MergeGrid merge_grid(std::span<const scan::AlignedScan> scans, const MergeOptions& opts = {});

// The indices, in order, of the scans that can change a voxel of `box` of
// the grid (opts.grid, or merge_grid's): a scan whose image, ramp and
// carving (or ramp alone without carving) miss the box cannot. Merging the
// box from only these scans gives what merging it from all of them gives.
// Conservative: a scan listed may still leave the box as it is. O(scan
// vertices).
std::vector<std::size_t> scans_reaching(std::span<const scan::AlignedScan> scans, const MergeOptions& opts, Box box);

// For each box of the grid: the scans that reach it (as scans_reaching
// finds them) and the estimate of its merge from those scans alone (as
// estimate_merge_memory gives it with the box as region). What does not
// depend on the box is worked out once per scan. InputError as merge_scans,
// and for a box that is empty or not inside the grid.
struct RegionPlan {
  std::vector<std::size_t> scans;
  MergeEstimate estimate;
};
std::vector<RegionPlan> plan_regions(std::span<const scan::AlignedScan> scans, const MergeOptions& opts,
                                     std::span<const Box> boxes, bool with_evidence = false);

// InputError as merge_scans for bad options or scans. The SEEN count is
// estimated from the number of cells (about 4 voxels or 2 point spacings
// on a side) the scan points fall in; docs/evidence/memory.md gives how
// it compares with measured merges.
MergeEstimate estimate_merge_memory(std::span<const scan::AlignedScan> scans, const MergeOptions& opts = {},
                                    bool with_evidence = false);

// Merges the scans into a new volume. SEEN voxels hold the weighted mean
// signed distance along each scan's line of sight (voxel units, positive
// toward the scanner), the summed confidence weight and the weighted mean
// normal; voxels between a scanner and its observed surface beyond the ramp
// are EMPTY unless SEEN; the rest UNSEEN. Memory stays near the size of the
// RLE result (no dense grid of the whole box). InputError on bad options.
//
// Method: each scan's triangulated surface (ScanMesh, scan frame) is
// rendered into an orthographic depth image along the scan's z (pixel edge
// max(voxel, grid spacing) / 2, coarser if an image would pass 16M pixels;
// per pixel the front-most depth, the
// interpolated confidence and the normal in world). A voxel centre is mapped
// into that image; with the surface depth z_s found there (bilinear where the
// four pixels around it are surface and agree within 2 voxels, else the
// nearest pixel) its distance is d = (z - z_s) / voxel_size. For -ramp < d <=
// ramp the voxel gains weight w = confidence (times the back taper: 1 down
// to d = -ramp/2, then linear to 0 at -ramp), w * d and w * normal; for
// d > ramp it is carved. A SEEN voxel stores at least the smallest nonzero
// weight (1/256). A voxel that maps outside the
// image or onto a pixel with no surface is untouched by that scan. Scans are
// applied in order, so the result does not depend on `threads`.
//
// Grid: with bounds_m unset, the box of all scan vertices (world) grown by
// margin_voxels on every side; origin_m is its min corner (a voxel centre)
// and dims the fewest voxels that cover it. With bounds_m set, that box is
// used as is (no margin).
//
// Cost: per (y, z) line and scan, a few lookups in the image's min-max
// pyramid for the runs far in front of or behind the surface, and one
// visit per voxel near the scan's surface and silhouette; work split over
// lines with TBB. Each image is rendered and held only over the window of
// pixels that the merged grid (or region) maps to. Memory: those windows
// (about 12.2 bytes per pixel, the pyramid included) plus the RLE result.
// InputError (naming the field or the scan) for
// voxel_size_m not finite > 0, ramp_voxels not in [1, 16], margin_voxels
// not finite >= 0, threads < 0, bounds_m not min < max, no scans without
// bounds_m, a grid over volume::kMaxDimension voxels along an axis, or scan
// meshes whose normals/confidence do not match their vertices, whose
// triangles index past them, or with non-finite values.
volume::Volume merge_scans(std::span<const scan::AlignedScan> scans, const MergeOptions& opts = {});

// The merged volume and, beside it, where its evidence is weak.
struct MergeResult {
  volume::Volume volume;
  // Same grid: UNSEEN where the evidence of `volume` is weak (an EMPTY voxel
  // weakly carved, a SEEN voxel whose scans disagree; see MergeOptions),
  // EMPTY everywhere else. Run-length encoded, so it costs little. For the
  // handle stage (handles.h).
  volume::Volume weak_evidence;
};
// merge_scans, also counting how many scans carved each voxel and how close
// to their surface, and how much the scans that saw it agree. The volume is
// the same as merge_scans gives.
MergeResult merge_scans_with_evidence(std::span<const scan::AlignedScan> scans, const MergeOptions& opts = {});

namespace detail {
// For tests: false runs the voxel loop one voxel at a time where the
// processor would sort each chunk's voxels 8 at a time (AVX2) first. The
// volume is the same, bit for bit.
void use_vector_voxel_loop(bool on);
}  // namespace detail

}  // namespace holefill::merge
