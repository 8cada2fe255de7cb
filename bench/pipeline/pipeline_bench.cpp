// The whole pipeline, scans on disk to a closed mesh: the bundled bunny (10
// Cyberware scans, courtesy of the Stanford Computer Graphics Laboratory)
// at 1 mm and 0.5 mm, and the dragon of ../shared/data at 0.35 mm: VRIP's
// job (space carving, VRIP's hole filler, no operators), the cut with the
// flat caps it leaves (the default before the caps were shaped) and
// holefill's default (operators, minimum cut, handles, smooth caps).
// Reports scans/s, merged voxels/s, the stage times of the last run, the
// genus, and the process's peak memory (run one case alone,
// --benchmark_filter, for the peak of that case).
#include <filesystem>

#include <benchmark/benchmark.h>

#include "bench_util.h"
#include "pipeline/pipeline.h"

namespace holefill {
namespace {

enum Job { kVripJob = 0, kFlatCapsJob = 1, kDefaultJob = 2 };

void run(benchmark::State& state, const std::filesystem::path& conf) {
  pipeline::ReconstructOptions opts;
  opts.voxel_size_m = static_cast<double>(state.range(0)) * 1e-6;
  if (state.range(1) == kVripJob) {
    opts.filler = pipeline::Filler::kVrip;
    opts.recipe = "none";
  }
  if (state.range(1) == kFlatCapsJob) opts.smooth_caps = false;
  pipeline::ReconstructResult last;
  for (auto _ : state) {
    pipeline::ReconstructResult r = pipeline::reconstruct(conf, opts);
    state.PauseTiming();
    last = std::move(r);  // the previous result is freed outside the timed region
    state.ResumeTiming();
  }
  const volume::VolumeStats& m = last.merged;
  const double voxels = static_cast<double>(m.empty + m.unseen + m.seen);
  state.counters["scans/s"] =
      benchmark::Counter(static_cast<double>(last.scans), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["voxels/s"] = benchmark::Counter(voxels, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["merge_s"] = last.timings.merge_s;
  state.counters["ops_fill_s"] = last.timings.ops_s + last.timings.fill_s;
  state.counters["handles_s"] = last.timings.handles_s;
  state.counters["extract_s"] = last.timings.extract_s;
  state.counters["caps_s"] = last.timings.caps_s;
  state.counters["genus"] = static_cast<double>(last.report.genus.value_or(-1));
  state.counters["faces"] = static_cast<double>(last.report.faces);
  state.counters["peak_rss_MiB"] = bench::peak_rss_bytes() / (1 << 20);
  const char* labels[] = {"vrip", "cut, flat caps", "default"};
  state.SetLabel(labels[state.range(1)]);
}

void BM_ReconstructBunny(benchmark::State& state) {
  run(state, std::filesystem::path(HOLEFILL_DATA_DIR) / "bunny/scans/bun.conf");
}
void BM_ReconstructDragon(benchmark::State& state) {
  run(state, std::filesystem::path(HOLEFILL_SHARED_DATA_DIR) / "stanford/dragon_stand/dragonStandRight.conf");
}

BENCHMARK(BM_ReconstructBunny)
    ->ArgNames({"voxel_um", "job"})
    ->ArgsProduct({{1000, 500}, {kVripJob, kFlatCapsJob, kDefaultJob}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ReconstructDragon)
    ->ArgNames({"voxel_um", "job"})
    ->ArgsProduct({{350}, {kFlatCapsJob, kDefaultJob}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace holefill

BENCHMARK_MAIN();
