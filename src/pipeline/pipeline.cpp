#include "pipeline/pipeline.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include <tbb/task_arena.h>

#include "core/parallel.h"
#include "core/stopwatch.h"
#include "extract/extract.h"
#include "fill/fill.h"
#include "merge/merge.h"
#include "ops/ops.h"
#include "scan/scan.h"

namespace holefill::pipeline {
namespace {

// Drops the vertex-connected components with fewer than min_faces faces.
Mesh drop_small_components(const Mesh& mesh, std::size_t min_faces) {
  DisjointSets sets(mesh.positions.size());
  for (const auto& t : mesh.triangles) {
    sets.unite(t[0], t[1]);
    sets.unite(t[0], t[2]);
  }
  std::vector<std::size_t> faces(mesh.positions.size(), 0);
  for (const auto& t : mesh.triangles) ++faces[sets.find(t[0])];
  Mesh kept;
  kept.positions = mesh.positions;
  for (const auto& t : mesh.triangles)
    if (faces[sets.find(t[0])] >= min_faces) kept.triangles.push_back(t);
  return mesh::compact(kept);
}

// What the stages after the merge add to the merged volume, per voxel of
// the grid and per SEEN voxel (docs/evidence/memory.md: measured on the
// bunny, the dragon and the statue). The cut's graph holds about 0.8 bytes
// per UNSEEN voxel, the handle stage's grid (shared blocks away from the
// surface) about 0.2 bytes per voxel, one after the other: half a byte a
// voxel covers either where UNSEEN voxels are up to about half the grid.
// The mesh, the caps and the topology report grow with the surface, i.e.
// with SEEN.
constexpr double kAfterMergeBytesPerVoxel = 0.5;
constexpr double kAfterMergeBytesPerSeen = 8.0;

std::uint64_t after_merge_bytes(Dims dims, std::uint64_t seen) {
  return static_cast<std::uint64_t>(kAfterMergeBytesPerVoxel * static_cast<double>(dims.count()) +
                                    kAfterMergeBytesPerSeen * static_cast<double>(seen));
}

std::string grid_words(Dims d) {
  return "a " + std::to_string(d.x) + " x " + std::to_string(d.y) + " x " + std::to_string(d.z) + " grid";
}

}  // namespace

Filler parse_filler(std::string_view text) { return extract::parse_fill_rule(text, "filler"); }

void validate(const ReconstructOptions& opts) {
  auto fail = [](const std::string& what) { throw InputError("reconstruct: " + what); };
  if (!(opts.voxel_size_m > 0) || !std::isfinite(opts.voxel_size_m)) fail("voxel_size_m: must be a positive length");
  if (opts.threads < 0) fail("threads: must be >= 0");
  if (opts.ramp_voxels != 0 && !(opts.ramp_voxels >= 1 && opts.ramp_voxels <= 16))
    fail("ramp_voxels: " + std::to_string(opts.ramp_voxels) + " not in [1, 16]");
  if (!(opts.ramp_m > 0) || !std::isfinite(opts.ramp_m)) fail("ramp_m: must be a positive length");
  if (!(opts.deep_back_m >= 0) || !std::isfinite(opts.deep_back_m)) fail("deep_back_m: must be a length >= 0");
  // The stages' own options, checked by their modules before anything runs.
  handles::validate(opts.handles);
  fill::validate(opts.caps);
}

float ramp_voxels_for(const ReconstructOptions& opts) {
  if (opts.ramp_voxels > 0) return opts.ramp_voxels;
  return std::clamp(static_cast<float>(opts.ramp_m / opts.voxel_size_m), kMinRampVoxels, 16.0f);
}

merge::MergeOptions merge_options_for(const ReconstructOptions& opts) {
  return {.voxel_size_m = opts.voxel_size_m,
          .ramp_voxels = ramp_voxels_for(opts),
          // No scan reaches deeper than the largest grid: capped there, so
          // that a tiny voxel does not make the count infinite in float.
          .deep_back_voxels = static_cast<float>(std::min(opts.deep_back_m / opts.voxel_size_m, 1e7)),
          .carve = opts.carve,
          .carve_margin_voxels = opts.carve_margin_voxels,
          .bounds_m = opts.bounds_m,
          .threads = opts.threads};
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // KiB on Linux
}

namespace {

// The stages after the merge. The volume's evidence (volume.h) is read by
// the handle stage; the kept volume also gets the mask of what was UNSEEN
// before the cut.
ReconstructResult run_stages(volume::Volume volume, const ReconstructOptions& opts) {
  validate(opts);
  // The stages change the volume's voxels, never its evidence.
  const volume::Volume* weak_evidence = volume.evidence().weak ? &*volume.evidence().weak : nullptr;
  const auto steps = ops::parse_recipe(opts.recipe);
  ReconstructResult result;
  Stopwatch clock;
  result.ops_changed_voxels = ops::apply_recipe(volume, steps, {.threads = opts.threads, .progress = opts.progress});
  result.timings.ops_s = clock.lap();

  std::optional<volume::Volume> before_cut;
  if (opts.filler == Filler::kCut) {
    if (opts.remove_handles || opts.smooth_caps || opts.keep_volume)
      before_cut.emplace(handles::unseen_mask(volume));  // which voxels were UNSEEN
    result.cut = fill::fill_mincut(volume, {.threads = opts.threads, .progress = opts.progress});
    result.cut_outside_voxels = result.cut->outside;
  }
  result.timings.fill_s = clock.lap();
  if (before_cut && opts.remove_handles) {
    handles::HandleRemovalOptions stage = opts.handles;
    stage.evidence = handles::evidence_rule_for(volume, opts.handles.evidence);
    stage.weak_evidence = weak_evidence;
    stage.threads = opts.threads;
    stage.progress = opts.progress;
    result.handles = handles::remove_handles(volume, &*before_cut, stage);
  }
  result.timings.handles_s = clock.lap();

  result.mesh =
      extract::extract_mesh(volume, {.fill = opts.filler, .threads = opts.threads, .progress = opts.progress});
  result.timings.extract_s = clock.lap();
  if (before_cut && opts.smooth_caps) {
    // The kept volume holds the caps too; only then are the cut's positions kept.
    const std::vector<Vec3f> cut_positions = opts.keep_volume ? result.mesh.positions : std::vector<Vec3f>{};
    fill::SmoothCapsOptions caps = opts.caps;
    caps.grid_is_bound = opts.bounds_m.has_value();
    caps.threads = opts.threads;
    caps.progress = opts.progress;
    result.caps = fill::smooth_caps(result.mesh, volume, *before_cut, caps);
    if (opts.keep_volume) {
      result.caps_volume = fill::write_caps_to_volume(volume, result.mesh, cut_positions, *before_cut);
      // Caps that left the grid grew it (by never-observed voxels).
      const auto& g = result.caps_volume->grown;
      if (volume.dims() != before_cut->dims())
        before_cut = volume::grown_grid(*before_cut, {g[0], g[2], g[4]}, {g[1], g[3], g[5]}, volume::Element::unseen());
    }
  }
  if (!opts.keep_volume) before_cut.reset();
  result.timings.caps_s = clock.lap();

  if (opts.filler == Filler::kFan) result.mesh = mesh::fill_fan(result.mesh).mesh;
  if (opts.min_component_faces > 0) result.mesh = drop_small_components(result.mesh, opts.min_component_faces);
  result.timings.fan_s = clock.lap();

  // The report needs the mesh only: a volume that is not kept goes first.
  if (!opts.keep_volume) volume = volume::Volume({1, 1, 1}, volume.voxel_size_m(), volume.origin_m());
  if (opts.progress) opts.progress("report", 0.0);
  result.report = mesh::topology_report(result.mesh);
  result.timings.report_s = clock.lap();
  const Timings& t = result.timings;
  result.timings.total_s = t.ops_s + t.fill_s + t.handles_s + t.extract_s + t.caps_s + t.fan_s + t.report_s;
  result.timings.peak_rss_mb = peak_rss_mb();
  if (opts.keep_volume) {
    volume::Evidence kept{.weak = volume.evidence().weak,
                          .unseen_before_fill = std::move(before_cut),
                          .scan_disagreement_m = volume.evidence().scan_disagreement_m,
                          .scan_spacing_m = volume.evidence().scan_spacing_m};
    volume.set_evidence(std::move(kept));
    result.volume.emplace(std::move(volume));
  }
  return result;
}

// The stages in an arena of opts.threads: the stages with options of their
// own take the count there too, and whatever else runs in parallel (the
// mask of what was UNSEEN) stays within it.
ReconstructResult reconstruct_merged(volume::Volume volume, const ReconstructOptions& opts) {
  tbb::task_arena arena(arena_threads(opts.threads));
  return arena.execute([&] { return run_stages(std::move(volume), opts); });
}

}  // namespace

std::uint64_t estimate_memory_bytes(const volume::Volume& volume) {
  const volume::VolumeStats stats = volume::volume_stats(volume);
  return estimate_memory_bytes(volume.dims(), static_cast<std::uint64_t>(stats.seen));
}

std::uint64_t estimate_memory_bytes(Dims dims, std::uint64_t seen_voxels) {
  return kBaseMemoryBytes + after_merge_bytes(dims, seen_voxels);
}

ReconstructResult reconstruct_volume(volume::Volume volume, const ReconstructOptions& opts) {
  if (opts.max_memory_bytes != 0)
    check_memory(estimate_memory_bytes(volume), opts.max_memory_bytes, "reconstruct", grid_words(volume.dims()));
  return reconstruct_merged(std::move(volume), opts);
}

std::optional<align::AlignOptions> align_options_for(const ReconstructOptions& opts) {
  if (!opts.align) return std::nullopt;
  align::AlignOptions out = opts.alignment;
  out.threads = opts.threads;
  out.progress = opts.progress;
  return out;
}

std::optional<align::AlignResult> align_poses(std::vector<scan::AlignedScan>& scans,
                                              const std::optional<align::AlignOptions>& alignment) {
  if (!alignment) return std::nullopt;
  align::AlignResult result = align::align_scans(scans, *alignment);
  for (std::size_t i = 0; i < scans.size(); ++i) scans[i].to_world = result.poses[i];
  return result;
}

double median_grid_spacing_m(std::span<const scan::AlignedScan> scans) {
  std::vector<float> spacings;
  for (const scan::AlignedScan& s : scans) spacings.push_back(s.mesh.grid_spacing_m);
  if (spacings.empty()) return 0.0;
  std::nth_element(spacings.begin(), spacings.begin() + static_cast<std::ptrdiff_t>(spacings.size() / 2),
                   spacings.end());
  return spacings[spacings.size() / 2];
}

MergedScans align_and_merge(std::vector<scan::AlignedScan>& scans, const std::optional<align::AlignOptions>& alignment,
                            const merge::MergeOptions& merge_opts) {
  MergedScans out{.volume = volume::Volume({1, 1, 1}, 1.0, {0, 0, 0})};
  Stopwatch clock;
  out.alignment = align_poses(scans, alignment);
  out.align_s = clock.lap();
  const double spacing_m = median_grid_spacing_m(scans);  // merge_opts.images_rendered may free the meshes
  merge::MergeResult merged = merge::merge_scans_with_evidence(scans, merge_opts);
  merged.volume.set_evidence({.weak = std::move(merged.weak_evidence),
                              .scan_disagreement_m = out.alignment ? out.alignment->after.median_m : 0.0,
                              .scan_spacing_m = spacing_m});
  out.volume = std::move(merged.volume);
  out.merge_s = clock.lap();
  return out;
}

ReconstructResult reconstruct(const std::filesystem::path& conf, const ReconstructOptions& opts) {
  validate(opts);
  ops::parse_recipe(opts.recipe);  // fail on a bad recipe before the long work
  Stopwatch clock, total;
  // opts.threads bounds every stage: the stages with options of their own
  // take it there; loading the scans and the evaluation run in this arena.
  tbb::task_arena arena(arena_threads(opts.threads));
  std::vector<scan::AlignedScan> scans;
  arena.execute([&] { scans = scan::load_scans(conf, {}, opts.progress); });
  const double load_s = clock.lap();
  merge::MergeOptions merge_opts = merge_options_for(opts);
  merge_opts.progress = opts.progress;
  // The memory check runs on the given poses, before the alignment: the
  // refined poses move the scans by a fraction of a voxel's worth of grid.
  if (opts.max_memory_bytes != 0) {
    const merge::MergeEstimate e = merge::estimate_merge_memory(scans, merge_opts, true);
    check_memory(kBaseMemoryBytes + e.bytes + after_merge_bytes(e.dims, e.seen_voxels), opts.max_memory_bytes,
                 "reconstruct",
                 grid_words(e.dims) + ", about " + std::to_string(e.seen_voxels) + " SEEN voxels; the merge " +
                     format_bytes(e.bytes));
  }
  const double check_s = clock.lap();  // the memory estimate, counted with the merge
  std::size_t points = 0;
  for (const auto& s : scans) points += s.scan.points.size();
  const std::size_t scan_count = scans.size();
  // Once the merge has rendered the scans' depth images, nothing needs the
  // scans but the evaluation, and that only their points: freed there, the
  // scans and the images are not held together at the merge's peak.
  merge_opts.images_rendered = [&] {
    for (scan::AlignedScan& s : scans) {
      s.mesh = {};
      if (!opts.evaluate) s.scan = {};
    }
  };
  MergedScans merged = align_and_merge(scans, align_options_for(opts), merge_opts);
  clock.lap();
  merged.merge_s += check_s;
  const volume::VolumeStats merged_stats = volume::volume_stats(merged.volume);
  const double stats_s = clock.lap();

  ReconstructResult result = reconstruct_merged(std::move(merged.volume), opts);
  result.timings.load_s = load_s;
  result.timings.align_s = merged.align_s;
  result.alignment = std::move(merged.alignment);
  result.timings.merge_s = merged.merge_s;
  result.timings.stats_s = stats_s;
  result.timings.total_s = total.lap();
  result.timings.peak_rss_mb = peak_rss_mb();
  result.merged = merged_stats;
  result.scans = scan_count;
  result.scan_points = points;
  result.ramp_voxels = ramp_voxels_for(opts);
  if (opts.evaluate) evaluate(result, scans, opts);
  return result;
}

void evaluate(ReconstructResult& result, std::span<const scan::AlignedScan> scans, const ReconstructOptions& opts) {
  Stopwatch clock;
  std::vector<Vec3f> world;
  std::size_t points = 0;
  for (const auto& s : scans) points += s.scan.points.size();
  world.reserve(points);
  for (const auto& s : scans)
    for (const Vec3f& p : s.scan.points) world.push_back(s.to_world.to_world(p));
  tbb::task_arena arena(arena_threads(opts.threads));
  arena.execute([&] {
    result.scan_to_mesh = eval::point_to_mesh(world, result.mesh);
    result.invented = eval::invented_surface(result.mesh, world, opts.invented_threshold_m);
    result.vertex_distance_m = eval::vertex_distance_to_points(result.mesh, world, 2 * opts.invented_threshold_m);
  });
  result.timings.eval_s = clock.lap();
}

}  // namespace holefill::pipeline
