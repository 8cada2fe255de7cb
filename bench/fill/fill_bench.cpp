// The minimum-cut fill alone (fill.h): UNSEEN voxels labelled per second,
// the nodes of the coarse and the exact graph, the seconds of each step and
// peak memory. Inputs: the bundled bunny merged at 0.5 mm with the default
// recipe applied, as reconstruct does before the cut; and any volume in
// HOLEFILL_CUT_VOLUME (e.g. the dragon: `holefill merge ... -o d.hfv`,
// `holefill ops d.hfv --ops dilate:1,erode:1 -o d_ops.hfv`). Each
// iteration cuts a fresh copy made while the timer is paused.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <optional>

#include "bench_util.h"
#include "fill/fill.h"
#include "merge/merge.h"
#include "ops/ops.h"
#include "scan/scan.h"

namespace holefill {
namespace {

const volume::Volume& bunny() {
  static const volume::Volume v = [] {
    const auto scans = scan::load_scans(std::filesystem::path(HOLEFILL_DATA_DIR) / "bunny/scans/bun.conf", {}, {});
    volume::Volume merged =
        merge::merge_scans(scans, {.voxel_size_m = 0.0005, .ramp_voxels = 4, .carve_margin_voxels = 1});
    ops::apply_recipe(merged, ops::parse_recipe("dilate:1,erode:1"), {});
    return merged;
  }();
  return v;
}

void run_cut(benchmark::State& state, const volume::Volume& input) {
  fill::MinCutStats last;
  for (auto _ : state) {
    state.PauseTiming();
    volume::Volume v = input;
    state.ResumeTiming();
    last = fill::fill_mincut(v, {});
    benchmark::DoNotOptimize(last);
  }
  state.counters["unseen/s"] =
      benchmark::Counter(static_cast<double>(last.unseen), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["unseen"] = static_cast<double>(last.unseen);
  state.counters["nodes"] = static_cast<double>(last.nodes);
  state.counters["coarse_nodes"] = static_cast<double>(last.coarse_nodes);
  state.counters["cut_faces"] = static_cast<double>(last.cut_faces);
  state.counters["coarse_s"] = last.coarse_s;
  state.counters["build_s"] = last.build_s;
  state.counters["flow_s"] = last.flow_s;
  state.counters["relabel_s"] = last.relabel_s;
  state.counters["graph_MiB"] = static_cast<double>(last.graph_bytes) / (1 << 20);
  state.counters["peak_rss_MiB"] = bench::peak_rss_bytes() / (1 << 20);
}

void BM_MinCutBunny(benchmark::State& state) { run_cut(state, bunny()); }
BENCHMARK(BM_MinCutBunny)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_MinCutFile(benchmark::State& state) {
  static const std::optional<volume::Volume> v = []() -> std::optional<volume::Volume> {
    const char* path = std::getenv("HOLEFILL_CUT_VOLUME");
    if (!path) return std::nullopt;
    return volume::read_volume(path);
  }();
  if (!v) {
    state.SkipWithError("set HOLEFILL_CUT_VOLUME to a volume (.hfv) to cut");
    return;
  }
  run_cut(state, *v);
}
BENCHMARK(BM_MinCutFile)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
}  // namespace holefill

BENCHMARK_MAIN();
