// The RLE volume on a 512^3 sphere band: memory per voxel against a dense
// 8-byte array, line decode/encode throughput, .hfv write/read throughput.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "bench_util.h"
#include "volume/sphere_volume.h"

namespace holefill::bench {
namespace {

const volume::Volume& sphere() {
  static const volume::Volume vol = sphere_volume();
  return vol;
}

void report_memory(benchmark::State& state, const volume::Volume& vol) {
  const double voxels = static_cast<double>(vol.dims().count());
  state.counters["bytes_per_voxel"] = static_cast<double>(vol.memory_bytes()) / voxels;
  state.counters["fraction_of_dense"] = static_cast<double>(vol.memory_bytes()) / (8.0 * voxels);
  state.counters["peak_rss_bytes"] = peak_rss_bytes();
}

void BM_VolumeMemory(benchmark::State& state) {
  const volume::Volume& vol = sphere();
  for (auto _ : state) benchmark::DoNotOptimize(vol.memory_bytes());
  const volume::VolumeStats stats = volume::volume_stats(vol);
  state.counters["seen_voxels"] = static_cast<double>(stats.seen);
  state.counters["runs"] = static_cast<double>(stats.runs);
  report_memory(state, vol);
}
BENCHMARK(BM_VolumeMemory)->Iterations(1);

void BM_ReadAllLines(benchmark::State& state) {
  const volume::Volume& vol = sphere();
  const Dims d = vol.dims();
  std::vector<volume::Element> line(static_cast<std::size_t>(d.x));
  for (auto _ : state)
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y) {
        vol.read_line(y, z, line);
        benchmark::DoNotOptimize(line.data());
      }
  state.counters["voxels_per_s"] =
      benchmark::Counter(static_cast<double>(d.count()), benchmark::Counter::kIsIterationInvariantRate);
  report_memory(state, vol);
}
BENCHMARK(BM_ReadAllLines)->Unit(benchmark::kMillisecond);

void BM_ReencodeAllLines(benchmark::State& state) {
  volume::Volume vol = sphere();
  const Dims d = vol.dims();
  std::vector<volume::Element> line(static_cast<std::size_t>(d.x));
  for (auto _ : state)
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y) {
        vol.read_line(y, z, line);
        vol.write_line(y, z, line);
      }
  state.counters["voxels_per_s"] =
      benchmark::Counter(static_cast<double>(d.count()), benchmark::Counter::kIsIterationInvariantRate);
  report_memory(state, vol);
}
BENCHMARK(BM_ReencodeAllLines)->Unit(benchmark::kMillisecond);

void BM_WriteReadHfv(benchmark::State& state) {
  const volume::Volume& vol = sphere();
  const auto path = std::filesystem::temp_directory_path() / "holefill_bench_sphere.hfv";
  for (auto _ : state) {
    volume::write_volume(vol, path);
    benchmark::DoNotOptimize(volume::read_volume(path).dims());
  }
  state.counters["file_bytes"] = static_cast<double>(std::filesystem::file_size(path));
  state.counters["voxels_per_s"] =
      benchmark::Counter(static_cast<double>(vol.dims().count()), benchmark::Counter::kIsIterationInvariantRate);
  std::filesystem::remove(path);
  report_memory(state, vol);
}
BENCHMARK(BM_WriteReadHfv)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
}  // namespace holefill::bench

BENCHMARK_MAIN();
