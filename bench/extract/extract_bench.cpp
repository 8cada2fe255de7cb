// Extraction throughput on a 256^3 synthetic sphere volume (built once,
// outside the timed loop): voxels/s and triangles/s at 1 and 2 threads,
// for both fill modes, with the process's peak memory.
#include <benchmark/benchmark.h>

#include "bench_util.h"
#include "extract/extract.h"
#include "synth/synth.h"

namespace holefill {
namespace {

const volume::Volume& sphere_volume() {
  static const volume::Volume vol = [] {
    synth::SynthOptions o;
    o.shape = shapes::Kind::kSphere;
    o.voxel = 2.0f / 247.0f;  // 2 / voxel + 1 + 2 * margin = 256 voxels a side
    o.margin = 4;
    o.views = 14;
    return synth::synthesize(o);
  }();
  return vol;
}

void BM_Extract(benchmark::State& state) {
  const volume::Volume& vol = sphere_volume();
  extract::ExtractOptions opts;
  opts.threads = static_cast<int>(state.range(0));
  opts.fill = state.range(1) != 0 ? extract::Fill::kVrip : extract::Fill::kNone;
  std::size_t triangles = 0;
  for (auto _ : state) {
    const Mesh mesh = extract::extract_mesh(vol, opts);
    triangles = mesh.face_count();
    benchmark::DoNotOptimize(mesh.positions.data());
  }
  const double voxels = static_cast<double>(vol.dims().count());
  state.counters["voxels/s"] = benchmark::Counter(voxels, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["triangles/s"] =
      benchmark::Counter(static_cast<double>(triangles), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["triangles"] = static_cast<double>(triangles);
  state.counters["dim"] = vol.dims().x;
  state.counters["volume_MiB"] = static_cast<double>(vol.memory_bytes()) / (1 << 20);
  state.counters["peak_rss_MiB"] = bench::peak_rss_bytes() / (1 << 20);
}
BENCHMARK(BM_Extract)
    ->ArgNames({"threads", "vrip"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace holefill

BENCHMARK_MAIN();
