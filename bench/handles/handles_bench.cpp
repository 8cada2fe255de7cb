// The handle stage alone (handles.h), and the hole listing (fill.h), voxels of the volume per second and
// peak memory: on the bundled bunny merged at 0.5 mm and cut as reconstruct
// does (the default removal), and on a synthetic triple torus (locating
// every handle; removing all three). Inputs are built once, outside the
// timed loop; each iteration works on a fresh copy made while paused.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "bench_util.h"
#include "fill/fill.h"
#include "handles/handles.h"
#include "merge/merge.h"
#include "ops/ops.h"
#include "scan/scan.h"
#include "synth/synth.h"

namespace holefill {
namespace {

struct Case {
  volume::Volume before_cut, filled;
};

Case make_case(volume::Volume merged) {
  ops::apply_recipe(merged, ops::parse_recipe("dilate:1,erode:1"), {});
  Case c{handles::unseen_mask(merged), merged};
  fill::fill_mincut(c.filled, {});
  return c;
}

const Case& bunny() {
  static const Case c = [] {
    const auto scans = scan::load_scans(std::filesystem::path(HOLEFILL_DATA_DIR) / "bunny/scans/bun.conf", {}, {});
    return make_case(merge::merge_scans(scans, {.voxel_size_m = 0.0005, .ramp_voxels = 4, .carve_margin_voxels = 1}));
  }();
  return c;
}

const volume::Volume& triple_torus() {
  static const volume::Volume v = [] {
    synth::SynthOptions o;
    o.shape = shapes::Kind::kTripleTorus;
    o.voxel = 0.02f;
    o.views = 30;
    return synth::synthesize(o);
  }();
  return v;
}

void report(benchmark::State& state, const volume::Volume& v) {
  state.counters["voxels/s"] =
      benchmark::Counter(static_cast<double>(v.dims().count()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["voxels"] = static_cast<double>(v.dims().count());
  state.counters["peak_rss_MiB"] = bench::peak_rss_bytes() / (1 << 20);
}

void BM_RemoveHandlesBunny(benchmark::State& state) {
  const Case& c = bunny();
  for (auto _ : state) {
    state.PauseTiming();
    volume::Volume v = c.filled;
    state.ResumeTiming();
    const handles::HandleRemovalStats s = handles::remove_handles(v, &c.before_cut, {});
    benchmark::DoNotOptimize(s.after.genus);
  }
  report(state, c.filled);
}
BENCHMARK(BM_RemoveHandlesBunny)->Unit(benchmark::kMillisecond);

void BM_FindHandlesTripleTorus(benchmark::State& state) {
  const volume::Volume& v = triple_torus();
  for (auto _ : state) {
    const handles::HandleReport r =
        handles::find_handles(v, nullptr, {.radius_voxels = static_cast<int>(state.range(0))});
    benchmark::DoNotOptimize(r.handles.size());
  }
  report(state, v);
}
BENCHMARK(BM_FindHandlesTripleTorus)->ArgName("radius")->Arg(8)->Arg(24)->Unit(benchmark::kMillisecond);

void BM_RemoveAllHandlesTripleTorus(benchmark::State& state) {
  const volume::Volume& original = triple_torus();
  for (auto _ : state) {
    state.PauseTiming();
    volume::Volume v = original;
    state.ResumeTiming();
    const handles::HandleRemovalStats s =
        handles::remove_handles(v, nullptr, {.genus_target = 0, .evidence = handles::kAnyEvidence});
    benchmark::DoNotOptimize(s.after.genus);
  }
  report(state, original);
}
BENCHMARK(BM_RemoveAllHandlesTripleTorus)->Unit(benchmark::kMillisecond);

// The holes the cut closed (fill::find_holes), on the same cut bunny.
void BM_FindHolesBunny(benchmark::State& state) {
  const Case& c = bunny();
  for (auto _ : state) {
    const std::vector<fill::Hole> holes = fill::find_holes(c.filled);
    benchmark::DoNotOptimize(holes.size());
  }
  report(state, c.filled);
}
BENCHMARK(BM_FindHolesBunny)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace holefill

BENCHMARK_MAIN();
