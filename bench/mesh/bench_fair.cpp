// Fairing of caps (mesh::fair_vertices): a marching-cubes sphere of radius
// 35 at spacing 0.5 whose top (a cone of 20 to 60 degrees) was flattened
// onto its lid and set free, solved on the height-field grid; and a cap of
// 120 degrees sunk to 0.9 of the radius, which is no height field over any
// plane and is faired on the mesh itself (the fallback). Reports free
// vertices per second and the process's peak memory.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "bench_util.h"
#include "mesh/mesh.h"
#include "shapes/shapes.h"

namespace holefill {
namespace {

constexpr float kRadius = 35.0f;

struct Cap {
  Mesh mesh;
  std::vector<std::uint8_t> free;
  std::size_t free_count = 0;
};

// The sphere's top within half_angle_deg of +y, flattened onto its lid or
// sunk toward the centre.
Cap cap(float half_angle_deg, bool sunk) {
  Cap c;
  c.mesh = shapes::shape_mesh({.kind = shapes::Kind::kSphere, .scale = kRadius}, 0.5f);
  c.free.assign(c.mesh.positions.size(), 0);
  const float lid = kRadius * std::cos(half_angle_deg * 3.14159265f / 180);
  for (std::size_t v = 0; v < c.mesh.positions.size(); ++v) {
    Vec3f& p = c.mesh.positions[v];
    if (p.y <= lid) continue;
    c.free[v] = 1;
    ++c.free_count;
    if (sunk)
      p = p * 0.9f;
    else
      p.y = lid;
  }
  return c;
}

void BM_FairCap(benchmark::State& state) {
  const Cap c = cap(static_cast<float>(state.range(0)), state.range(1) != 0);
  mesh::FairResult last;
  for (auto _ : state) last = mesh::fair_vertices(c.mesh, c.free, {.threads = 1});
  state.counters["free_vertices"] = static_cast<double>(c.free_count);
  state.counters["free_vertices/s"] =
      benchmark::Counter(static_cast<double>(c.free_count), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["on_mesh"] = static_cast<double>(last.mesh_regions);
  state.counters["peak_rss_MiB"] = bench::peak_rss_bytes() / (1 << 20);
}
BENCHMARK(BM_FairCap)
    ->ArgNames({"half_angle_deg", "sunk"})
    ->Args({20, 0})
    ->Args({40, 0})
    ->Args({60, 0})
    ->Args({120, 1})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace holefill

BENCHMARK_MAIN();
