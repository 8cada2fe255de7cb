#pragma once
// holefill::align: refine the rigid poses of range scans against each other
// before merging (multi-view point-to-plane ICP), so that two scans of one
// surface agree to within the scanner's noise and the merge sees one surface
// where misregistration made two (a source of handles in thin parts).
//
// Method (docs/pipeline.md, "Alignment"):
// - Samples: every scan's grid points at a spacing of about sample_spacing_m
//   (by default chosen per scan for about target_samples samples), skipping points near the grid's border and holes and
//   at grazing angles (triangulation confidence below min_confidence): silhouettes are where range scanners put their
//   stray points.
// - Correspondences, for each ordered pair of scans (a, b): a sample of a,
//   its nearest point of b (a nanoflann k-d tree over b's points, in b's own
//   frame, built once), kept if closer than the stage's distance, if that
//   point is itself a confident one (not on b's border, so a sample beyond
//   b's edge does not pull toward it) and if the two normals agree within
//   max_normal_angle_deg (the front and back of a thin part never match).
//   The residual is point-to-plane along b's normal, weighted by both
//   confidences and a Tukey biweight of the stage's distance.
// - The pose graph: the scans are its nodes, the pairs whose overlap reaches
//   min_overlap its edges. Every iteration solves one global linearised
//   least-squares problem over all poses at once (each edge contributing its
//   point-to-plane terms, both directions), with one scan fixed per
//   connected part of the graph: errors spread over the whole ring of a
//   turntable instead of accumulating from one pair to the next, as chained
//   pairwise ICP does. The system is sparse (6 unknowns per scan, a 6x6
//   block per edge) and solved by Eigen's sparse Cholesky (LDLT).
// - Stages: the correspondence distance starts at initial_distance_m and
//   halves down to final_distance_m; a stage ends when no scan moves more
//   than 2% of its distance in an iteration, the last stage when none moves
//   more than tolerance_m.
// Deterministic for any thread count: every pair's sums run in sample order
// and the pairs are added in a fixed order.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "core/core.h"
#include "scan/scan.h"

namespace holefill::align {

struct AlignOptions {
  double initial_distance_m = 0.004;  // first stage's correspondence distance, metres (> 0)
  double final_distance_m = 0.0005;   // last stage's, metres, in (0, initial_distance_m]
  // Distance between the ICP samples of a scan, metres (>= 0); 0 = for each
  // scan the spacing that gives it about target_samples samples (from its
  // point count and grid spacing), so that small objects and fine details
  // get as many matches as large statues.
  double sample_spacing_m = 0;
  std::size_t target_samples = 4000;  // [100, 10^7]
  float min_confidence = 0.4f;        // samples and matched points need this confidence, [0, 1)
  float max_normal_angle_deg = 45;    // normals of a match agree within this, (0, 90]
  // A pair of scans is an edge of the pose graph when this fraction of their
  // samples (both ways) match at the first stage's distance, (0, 1].
  double min_overlap = 0.05;
  std::size_t min_matches = 50;       // ... and at least this many samples match
  double tolerance_m = 1e-6;          // the last stage ends when no scan moves more, metres (> 0)
  int max_iterations_per_stage = 20;  // [1, 1000]
  // Residuals are reported for matches closer than this (the same rule as
  // the correspondences otherwise), before and after, metres (> 0).
  double residual_distance_m = 0.002;
  int fixed_scan = 0;     // the scan whose pose is kept, [0, scans)
  int threads = 0;        // 0 = all cores
  ProgressFn progress{};  // stage "align"
};

// Point-to-plane residuals |n . (p - q)| of the matches of a pair (or of all
// pairs), metres.
struct Residuals {
  std::size_t matches = 0;
  double median_m = 0, p90_m = 0;
};

struct PairReport {
  int a = 0, b = 0;    // scan indices, a < b
  double overlap = 0;  // fraction of both scans' samples that match the other (before)
  bool edge = false;   // used as an edge of the pose graph
  Residuals before, after;
};

struct ScanReport {
  std::size_t samples = 0;  // ICP samples of this scan
  bool fixed = false;       // its pose was kept (the fixed scan of its part of the graph)
  bool isolated = false;    // overlaps no other scan: left as it is
  double moved_m = 0;       // displacement of its samples' centroid, metres
  double rotated_deg = 0;   // angle of its change of rotation, degrees
};

struct AlignResult {
  std::vector<scan::RigidTransform> poses;  // refined to_world, one per scan
  std::vector<ScanReport> scans;
  std::vector<PairReport> pairs;  // every pair with any match at the residual distance, by (a, b)
  Residuals before, after;        // over all pairs; after = of the poses returned
  // The refined poses did not lower the median residual (exact poses, as
  // synthetic scans have): the given ones are returned, unchanged.
  bool kept_given = false;
  int edges = 0;       // pairs used by the pose graph
  int parts = 0;       // connected parts of the pose graph (isolated scans included)
  int iterations = 0;  // linear solves, all stages
  double seconds = 0;
};

// Refines the poses (to_world) of `scans`; their points, normals and
// confidences are read in their own frames (scan::load_scans gives them).
// The fixed scan keeps its pose; so does the lowest-numbered scan of every
// other part of the pose graph, and every isolated scan. InputError for an
// option out of range or fewer than one scan; NumericError if the solve
// fails.
AlignResult align_scans(std::span<const scan::AlignedScan> scans, const AlignOptions& opts = {});

// The residuals between every pair of scans at `poses`, with the rule of
// align_scans (samples, matching, residual_distance_m): the `before` and
// `pairs` of AlignResult without refining anything. InputError as above, or
// if poses.size() != scans.size().
AlignResult measure_alignment(std::span<const scan::AlignedScan> scans, std::span<const scan::RigidTransform> poses,
                              const AlignOptions& opts = {});

}  // namespace holefill::align
