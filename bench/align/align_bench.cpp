// Alignment (align.h): scans refined per second, samples matched per second
// and peak memory, on the bundled bunny (10 scans) and, where
// ../shared/data has it, the dragon (15 scans), with 1 and 2 threads. The
// scans are loaded once, outside the timed loop.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <vector>

#include "align/align.h"
#include "bench_util.h"
#include "scan/scan.h"

namespace holefill {
namespace {

const std::vector<scan::AlignedScan>& scans_of(const std::filesystem::path& conf) {
  static std::vector<std::pair<std::filesystem::path, std::vector<scan::AlignedScan>>> cache;
  for (const auto& [path, scans] : cache)
    if (path == conf) return scans;
  cache.emplace_back(conf, scan::load_scans(conf, {}, {}));
  return cache.back().second;
}

void run(benchmark::State& state, const std::filesystem::path& conf) {
  if (!std::filesystem::exists(conf)) {
    state.SkipWithError(("missing " + conf.string()).c_str());
    return;
  }
  const auto& scans = scans_of(conf);
  align::AlignResult r;
  for (auto _ : state) {
    r = align::align_scans(scans, {.threads = static_cast<int>(state.range(0))});
    benchmark::DoNotOptimize(r.poses.data());
  }
  std::size_t samples = 0;
  for (const align::ScanReport& s : r.scans) samples += s.samples;
  state.counters["scans/s"] =
      benchmark::Counter(static_cast<double>(scans.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["sample_iterations/s"] =
      benchmark::Counter(static_cast<double>(samples) * r.iterations, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["iterations"] = r.iterations;
  state.counters["edges"] = r.edges;
  state.counters["peak_rss_MiB"] = bench::peak_rss_bytes() / (1 << 20);
}

void BM_AlignBunny(benchmark::State& state) {
  run(state, std::filesystem::path(HOLEFILL_DATA_DIR) / "bunny/scans/bun.conf");
}
void BM_AlignDragon(benchmark::State& state) {
  run(state, std::filesystem::path(HOLEFILL_SHARED_DATA_DIR) / "stanford/dragon_stand/dragonStandRight.conf");
}

BENCHMARK(BM_AlignBunny)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_AlignDragon)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace holefill

BENCHMARK_MAIN();
