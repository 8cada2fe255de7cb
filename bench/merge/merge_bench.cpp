// Merge throughput on the bundled bunny (10 Cyberware scans, loaded and
// triangulated once, outside the timed loop) at 0.5 mm and 1 mm voxels with
// carving, at 1 and 2 threads: voxels/s, scans/s, the volume's size and the
// process's peak memory (run one size alone, --benchmark_filter, for the
// peak of that size; the loaded scans are part of it).
#include <benchmark/benchmark.h>

#include "bench_util.h"
#include "merge/merge.h"

namespace holefill {
namespace {

const std::vector<scan::AlignedScan>& bunny_scans() {
  static const std::vector<scan::AlignedScan> scans = scan::load_scans(HOLEFILL_DATA_DIR "/bunny/scans/bun.conf");
  return scans;
}

void BM_MergeBunny(benchmark::State& state) {
  const std::vector<scan::AlignedScan>& scans = bunny_scans();
  merge::MergeOptions opts;
  opts.voxel_size_m = static_cast<double>(state.range(0)) * 1e-6;
  opts.threads = static_cast<int>(state.range(1));
  Dims dims;
  volume::VolumeStats stats;
  for (auto _ : state) {
    const volume::Volume vol = merge::merge_scans(scans, opts);
    state.PauseTiming();
    dims = vol.dims();
    stats = volume::volume_stats(vol);
    state.ResumeTiming();
  }
  state.counters["voxels/s"] =
      benchmark::Counter(static_cast<double>(dims.count()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["scans/s"] =
      benchmark::Counter(static_cast<double>(scans.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["seen"] = static_cast<double>(stats.seen);
  state.counters["volume_MiB"] = static_cast<double>(stats.memory_bytes) / (1 << 20);
  state.counters["peak_rss_MiB"] = bench::peak_rss_bytes() / (1 << 20);
}
BENCHMARK(BM_MergeBunny)
    ->ArgNames({"voxel_um", "threads"})
    ->Args({500, 1})
    ->Args({500, 2})
    ->Args({1000, 1})
    ->Args({1000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace holefill

BENCHMARK_MAIN();
