// Marching cubes throughput (triangles/s, voxels/s) and peak memory on a
// bumpy sphere at 256^3 and 512^3, with 1 thread and with all cores.
#include <benchmark/benchmark.h>

#include "bench_util.h"
#include "mesh/bench_field.h"
#include "mesh/mesh.h"

namespace {

void BM_MarchingCubes(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const auto& values = holefill::bench::bumpy_sphere_field(n);
  const holefill::mesh::DenseSampler field(values, {n, n, n});
  holefill::mesh::MarchingCubesOptions opts;
  opts.threads = threads;
  std::size_t triangles = 0;
  for (auto _ : state) {
    const holefill::Mesh mesh = holefill::mesh::marching_cubes(field, opts);
    triangles = mesh.triangles.size();
    benchmark::DoNotOptimize(mesh.positions.data());
  }
  holefill::bench::report_contouring(state, static_cast<double>(triangles), static_cast<double>(n) * n * n);
}

// threads 0 = all cores.
BENCHMARK(BM_MarchingCubes)
    ->ArgNames({"n", "threads"})
    ->Args({256, 1})
    ->Args({256, 0})
    ->Args({512, 1})
    ->Args({512, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
