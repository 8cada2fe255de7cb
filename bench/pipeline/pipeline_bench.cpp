// The whole pipeline on the bundled bunny (10 Cyberware scans, courtesy of
// the Stanford Computer Graphics Laboratory), scans on disk to a closed
// mesh, at 1 mm and 0.5 mm: VRIP's job (space carving, VRIP's hole filler,
// no operators) and holefill's default (operators + minimum-cut filling).
// Reports scans/s, merged voxels/s, the stage times of the last run, the
// genus, and the process's peak memory (run one case alone,
// --benchmark_filter, for the peak of that case).
#include <benchmark/benchmark.h>

#include "bench_util.h"
#include "pipeline/pipeline.h"

namespace holefill {
namespace {

enum Job { kVripJob = 0, kDefaultJob = 1 };

void BM_ReconstructBunny(benchmark::State& state) {
  pipeline::ReconstructOptions opts;
  opts.voxel_size_m = static_cast<double>(state.range(0)) * 1e-6;
  if (state.range(1) == kVripJob) {
    opts.filler = pipeline::Filler::kVrip;
    opts.recipe = "none";
  }
  pipeline::ReconstructResult last;
  for (auto _ : state) {
    pipeline::ReconstructResult r = pipeline::reconstruct(HOLEFILL_DATA_DIR "/bunny/scans/bun.conf", opts);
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
  state.counters["extract_s"] = last.timings.extract_s;
  state.counters["genus"] = static_cast<double>(last.report.genus.value_or(-1));
  state.counters["faces"] = static_cast<double>(last.report.faces);
  state.counters["peak_rss_MiB"] = bench::peak_rss_bytes() / (1 << 20);
  state.SetLabel(state.range(1) == kVripJob ? "vrip" : "default");
}
BENCHMARK(BM_ReconstructBunny)
    ->ArgNames({"voxel_um", "job"})
    ->Args({1000, kVripJob})
    ->Args({1000, kDefaultJob})
    ->Args({500, kVripJob})
    ->Args({500, kDefaultJob})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace holefill

BENCHMARK_MAIN();
