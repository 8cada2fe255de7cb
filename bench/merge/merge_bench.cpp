// Merge throughput on fixed scans, loaded and triangulated once, outside the
// timed loop: voxels/s (of the grid), scans/s, the volume's size and the
// process's peak memory (run one case alone, --benchmark_filter, for the
// peak of that case; the loaded scans are part of it).
//
// - BM_MergeBunny: the bundled bunny (10 Cyberware scans) with merge.h's
//   default options at 0.5 mm and 1 mm, at 1 and 2 threads.
// - BM_MergeBunnyReconstruct, BM_MergeDragonReconstruct: the merge that
//   `reconstruct` runs (pipeline::merge_options_for: the 2 mm ramp, the
//   deep-back rule, conservative carving, the weak evidence), at 2 threads,
//   the bunny at 1, 0.5 and 0.25 mm (the scaling with the voxel: the ratio
//   of times between two rows) and the dragon at 0.35 mm, if
//   ../shared/data/stanford holds it. `skip` 0 is the dense per-voxel
//   reference (MergeOptions::skip_far_runs = false), for the ratio of what
//   the pyramid saves.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <optional>
#include <vector>

#include "bench_util.h"
#include "merge/merge.h"
#include "pipeline/pipeline.h"

namespace holefill {
namespace {

const std::vector<scan::AlignedScan>& bunny_scans() {
  static const std::vector<scan::AlignedScan> scans = scan::load_scans(HOLEFILL_DATA_DIR "/bunny/scans/bun.conf");
  return scans;
}

constexpr const char* kDragonConf = HOLEFILL_SHARED_DATA_DIR "/stanford/dragon_stand/dragonStandRight.conf";

const std::vector<scan::AlignedScan>& dragon_scans() {
  static const std::vector<scan::AlignedScan> scans = scan::load_scans(kDragonConf);
  return scans;
}

// The counters every case reports, from the last iteration's volume.
void report(benchmark::State& state, const std::vector<scan::AlignedScan>& scans, const volume::Volume& vol) {
  const volume::VolumeStats stats = volume::volume_stats(vol);
  state.counters["voxels/s"] =
      benchmark::Counter(static_cast<double>(vol.dims().count()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["scans/s"] =
      benchmark::Counter(static_cast<double>(scans.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["Mvoxels"] = static_cast<double>(vol.dims().count()) / 1e6;
  state.counters["seen"] = static_cast<double>(stats.seen);
  state.counters["volume_MiB"] = static_cast<double>(stats.memory_bytes) / (1 << 20);
  state.counters["peak_rss_MiB"] = bench::peak_rss_bytes() / (1 << 20);
}

void BM_MergeBunny(benchmark::State& state) {
  const std::vector<scan::AlignedScan>& scans = bunny_scans();
  merge::MergeOptions opts;
  opts.voxel_size_m = static_cast<double>(state.range(0)) * 1e-6;
  opts.threads = static_cast<int>(state.range(1));
  std::optional<volume::Volume> vol;
  for (auto _ : state) {
    vol.reset();
    vol.emplace(merge::merge_scans(scans, opts));
  }
  report(state, scans, *vol);
}
BENCHMARK(BM_MergeBunny)
    ->ArgNames({"voxel_um", "threads"})
    ->Args({500, 1})
    ->Args({500, 2})
    ->Args({1000, 1})
    ->Args({1000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The merge of `reconstruct` at state.range(0) micrometres, 2 threads,
// skipping far runs if state.range(1).
void merge_as_reconstruct(benchmark::State& state, const std::vector<scan::AlignedScan>& scans) {
  pipeline::ReconstructOptions flags;
  flags.voxel_size_m = static_cast<double>(state.range(0)) * 1e-6;
  flags.threads = 2;
  merge::MergeOptions opts = pipeline::merge_options_for(flags);
  opts.skip_far_runs = state.range(1) != 0;
  std::optional<merge::MergeResult> result;
  for (auto _ : state) {
    result.reset();
    result.emplace(merge::merge_scans_with_evidence(scans, opts));
  }
  report(state, scans, result->volume);
}

void BM_MergeBunnyReconstruct(benchmark::State& state) { merge_as_reconstruct(state, bunny_scans()); }
BENCHMARK(BM_MergeBunnyReconstruct)
    ->ArgNames({"voxel_um", "skip"})
    ->Args({1000, 1})
    ->Args({500, 1})
    ->Args({500, 0})
    ->Args({250, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_MergeDragonReconstruct(benchmark::State& state) {
  if (!std::filesystem::exists(kDragonConf)) {
    state.SkipWithError("no dragon scans under ../shared/data/stanford");
    return;
  }
  merge_as_reconstruct(state, dragon_scans());
}
BENCHMARK(BM_MergeDragonReconstruct)
    ->ArgNames({"voxel_um", "skip"})
    ->Args({350, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace holefill

BENCHMARK_MAIN();
