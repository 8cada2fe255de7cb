#pragma once
// holefill::pipeline: range scans in, a mesh out: merge (VRIP-style, with
// space carving), the volume operators of a recipe, hole filling, marching
// cubes, optional mesh-domain fan filling, and the topology report.
#include <array>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "align/align.h"
#include "core/core.h"
#include "eval/eval.h"
#include "extract/extract.h"
#include "fill/fill.h"
#include "handles/handles.h"
#include "merge/merge.h"
#include "mesh/mesh.h"
#include "volume/volume.h"

namespace holefill::pipeline {

// How holes are closed: extraction's fill rule (extract.h), the one enum of
// them; reconstruct's default is kCut.
using Filler = extract::Fill;

Filler parse_filler(std::string_view text);  // "cut", "vrip", "fan", "none"; InputError naming "filler" otherwise
using extract::name;

// The default recipe of `reconstruct` (docs/evidence/recipe.md for the
// evidence): applied to the merged volume before filling.
inline constexpr std::string_view kDefaultRecipe = "dilate:1,erode:1";

// The narrowest default ramp, in voxels.
inline constexpr float kMinRampVoxels = 3.0f;

struct ReconstructOptions {
  double voxel_size_m = 0.0005;  // voxel edge, metres (> 0)
  // SEEN band half-width along the lines of sight, in metres; converted to
  // voxels and clamped to [kMinRampVoxels, 16] (see ramp_voxels_for).
  double ramp_m = 0.002;
  float ramp_voxels = 0.0f;  // if > 0: the half-width in voxels [1, 16], overriding ramp_m
  bool carve = true;         // space carving
  // Conservative carving (merge.h): carve only where a scan's surface
  // extends this many voxels all round, voxels [0, 8]. 1 reproduces VRIP's
  // -carve_conservative: the bunny at 0.5 mm with VRIP's rule has genus 198
  // (VRIP: 188), against 2201 with full carving (0); see docs/evidence/carving.md.
  float carve_margin_voxels = 1.0f;
  // Deep-back rule of the merge (merge.h, deep_back_voxels), as a length,
  // converted to voxels; 0 = off (VRIP's plain average). See
  // docs/pipeline.md, "Thin parts", for the default.
  double deep_back_m = 0.001;
  // World box to merge (min, max corners, metres); none = the scans' box
  // plus a margin (merge.h).
  std::optional<std::array<Vec3f, 2>> bounds_m{};
  std::string recipe{kDefaultRecipe};  // operators, as ops::parse_recipe; "none" = no operators
  Filler filler = Filler::kCut;
  // Connected components with fewer faces are dropped from the final mesh
  // (specks of isolated SEEN voxels); 0 keeps everything.
  std::size_t min_component_faces = 0;
  // After the cut (kCut only): remove specks, cavities and the handles whose
  // cheaper repair's loop is shorter than handles.max_loop_m, flipping only
  // voxels the evidence allows (handles.h; docs/pipeline.md for the
  // defaults). `handles` holds the stage's options as remove_handles takes
  // them; its evidence rule, weak-evidence mask and progress are set from
  // the volume and this struct. Locating the handles the stage leaves
  // (explain_kept: one more search, about as long as the stage's first,
  // where genus is left) is off here unless asked.
  bool remove_handles = true;
  handles::HandleRemovalOptions handles{.explain_kept = false};
  // After extraction (kCut only): shape each cap the cut made as its rim
  // and the observed surface round it imply: planar where a creased,
  // planar rim says the object stood on something, else faired to continue
  // the surface's tangent plane (continuity 1) and curvature (2), never
  // entering carved space nor reaching farther than the hole's size
  // warrants (fill::smooth_caps; docs/pipeline.md, "Shaping the caps";
  // docs/evidence/caps.md for the measurements behind the defaults).
  // false: the cut's flat lids. `caps` holds smooth_caps' options; its
  // grid_is_bound, threads and progress are set from this struct.
  bool smooth_caps = true;
  fill::SmoothCapsOptions caps{};
  // Refine the scans' poses against each other before merging (align.h);
  // `alignment` holds its options (its threads and progress are this
  // struct's). docs/pipeline.md, "Alignment", for why it is the default.
  bool align = true;
  align::AlignOptions alignment{};
  // Return the volume after operators and filling; with smooth_caps, the
  // caps' shape is written into its fill voxels (fill::write_caps_to_volume),
  // so extracting it gives the caps again. That costs time in the caps'
  // boxes only when this is set.
  bool keep_volume = false;
  // Measure fidelity against the scan points (eval.h): scan point to mesh
  // distances, and the area farther than invented_threshold_m from any point.
  bool evaluate = false;
  double invented_threshold_m = 0.002;
  int threads = 0;  // 0 = all cores
  // Refused up front (ResourceError, before the merge or the first stage
  // allocates) when the estimated peak memory exceeds this; 0 = no limit.
  std::uint64_t max_memory_bytes = 0;
  ProgressFn progress{};
};

// Seconds per stage, and the peak resident memory of the process. Every
// second of total_s belongs to a stage: the merged volume's statistics are
// stats_s, the topology report report_s.
struct Timings {
  double load_s = 0, align_s = 0, merge_s = 0, stats_s = 0, ops_s = 0, fill_s = 0, handles_s = 0, extract_s = 0,
         caps_s = 0, fan_s = 0, report_s = 0, total_s = 0;
  double eval_s = 0;  // not part of total_s
  double peak_rss_mb = 0;
};

struct ReconstructResult {
  Mesh mesh;  // world metres
  mesh::TopologyReport report;
  Timings timings;
  volume::VolumeStats merged;  // state counts after merging
  std::int64_t ops_changed_voxels = 0;
  std::int64_t cut_outside_voxels = 0;                 // kCut: UNSEEN voxels labelled outside
  std::optional<fill::MinCutStats> cut;                // kCut: the minimum cut's figures
  std::optional<handles::HandleRemovalStats> handles;  // kCut with remove_handles
  std::optional<align::AlignResult> alignment;         // with align
  std::optional<fill::SmoothCapsStats> caps;           // kCut with smooth_caps
  std::optional<fill::CapsVolumeStats> caps_volume;    // kCut with smooth_caps and keep_volume
  std::size_t scans = 0;
  std::size_t scan_points = 0;
  float ramp_voxels = 0;                          // the ramp the merge used
  std::optional<volume::Volume> volume;           // if keep_volume
  std::optional<eval::PointToMesh> scan_to_mesh;  // if evaluate
  std::optional<eval::InventedSurface> invented;  // if evaluate
  // If evaluate: per vertex of `mesh`, the distance to the nearest scan
  // point, metres, capped at twice invented_threshold_m (a vertex above the
  // threshold lies on invented surface); reconstruct writes it as the PLY
  // vertex property `quality`.
  std::vector<float> vertex_distance_m;
};

// InputError naming the option for options out of range (the stages'
// own options included), before anything runs.
void validate(const ReconstructOptions& opts);

// The memory every run takes whatever its input: the program, the scans'
// index, buffers (bytes; part of estimate_memory_bytes).
inline constexpr std::uint64_t kBaseMemoryBytes = 40'000'000;

// Runs the whole pipeline on a .conf of aligned range scans. Throws
// InputError for bad input or options (naming the file, line or option).
ReconstructResult reconstruct(const std::filesystem::path& conf, const ReconstructOptions& opts = {});

// reconstruct's evaluation (ReconstructOptions::evaluate) of result's
// mesh against every point of `scans`, placed by their to_world: fills
// scan_to_mesh, invented, vertex_distance_m and timings.eval_s. In an arena
// of opts.threads.
void evaluate(ReconstructResult& result, std::span<const scan::AlignedScan> scans, const ReconstructOptions& opts);

// The same from a volume that was already merged (e.g. a .hfv file): with
// the volume's evidence (as `merge` saves it), the result is the one
// reconstruct gives from the scans with the same options.
ReconstructResult reconstruct_volume(volume::Volume volume, const ReconstructOptions& opts = {});

// Scans merged as reconstruct merges them: aligned first when `alignment`
// is given (the scans' poses are then replaced by the refined ones), then
// merged with evidence, the weak-evidence mask set as the volume's evidence
// (volume::Evidence), so that a saved volume carries it.
struct MergedScans {
  volume::Volume volume;
  std::optional<align::AlignResult> alignment{};  // if aligned
  double align_s = 0, merge_s = 0;
};
MergedScans align_and_merge(std::vector<scan::AlignedScan>& scans, const std::optional<align::AlignOptions>& alignment,
                            const merge::MergeOptions& merge_opts);

// The two parts of align_and_merge that a merge in bricks shares: the
// scans' poses refined and set (none without `alignment`), and the scans'
// sample spacing as the merged volume's evidence records it (the median of
// their grid spacings; 0 for no scans).
std::optional<align::AlignResult> align_poses(std::vector<scan::AlignedScan>& scans,
                                              const std::optional<align::AlignOptions>& alignment);
double median_grid_spacing_m(std::span<const scan::AlignedScan> scans);

// The peak memory reconstruct_volume is estimated to need on `volume`
// (docs/evidence/memory.md). O(runs).
std::uint64_t estimate_memory_bytes(const volume::Volume& volume);
// The same for a grid of `dims` with `seen_voxels` SEEN voxels, before it
// exists (a mesh to be voxelised, say). O(1).
std::uint64_t estimate_memory_bytes(Dims dims, std::uint64_t seen_voxels);

// The ramp half-width in voxels that `opts` asks for: ramp_voxels if set,
// else ramp_m / voxel_size_m clamped to [kMinRampVoxels, 16]. Why a length:
// the band must cover the scanner's noise and misregistration, which do
// not shrink with the voxel; a band of a fixed number of voxels gets too
// thin at fine voxels, grazing lines of sight then carve EMPTY tunnels into
// the object and the genus goes up (bunny at 0.25 mm: ramp 4 voxels genus
// 74, 8 voxels genus 7; see docs/evidence/ramp.md).
float ramp_voxels_for(const ReconstructOptions& opts);

// The alignment options that `opts` asks for (its `alignment`, with its
// threads and progress), or none without opts.align.
std::optional<align::AlignOptions> align_options_for(const ReconstructOptions& opts);

// The merge options that `opts` asks for: voxel, ramp, carving, the
// deep-back rule, bounds and threads (the rest at merge.h's defaults).
merge::MergeOptions merge_options_for(const ReconstructOptions& opts);

// Peak resident set size of this process so far, in MiB.
double peak_rss_mb();

}  // namespace holefill::pipeline
