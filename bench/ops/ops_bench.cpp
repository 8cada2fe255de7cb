// Sweep throughput of each operator on the 512^3 sphere band, on 1 and 2
// threads, against a plain dense implementation of the same operator (a
// dense 8-byte element array, copied to a buffer each sweep, every voxel
// tested), as the thesis's pseudo-code does it; and diffusion in a box.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "bench_util.h"
#include "ops/ops.h"
#include "volume/sphere_volume.h"

namespace holefill::bench {
namespace {

using ops::Operator;
using volume::Element;
using volume::State;

const volume::Volume& sphere() {
  static const volume::Volume vol = sphere_volume();
  return vol;
}

const std::vector<Element>& dense_sphere() {
  static const std::vector<Element> dense = [] {
    const volume::Volume& vol = sphere();
    const Dims d = vol.dims();
    std::vector<Element> all(static_cast<std::size_t>(d.count()));
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y)
        vol.read_line(y, z, std::span(all).subspan((static_cast<std::size_t>(z) * d.y + y) * d.x, d.x));
    return all;
  }();
  return dense;
}

// One dense sweep; returns the number of voxels changed.
std::int64_t dense_sweep(const std::vector<Element>& old, std::vector<Element>& buffer, Dims d, Operator op) {
  buffer = old;
  const std::size_t sx = 1, sy = static_cast<std::size_t>(d.x), sz = sy * static_cast<std::size_t>(d.y);
  std::int64_t changed = 0;
  if (op == Operator::kExpand) {
    const auto limit = static_cast<float>(std::sin(22.5 * std::numbers::pi / 180.0));
    for (int z = 1; z < d.z - 1; ++z)
      for (int y = 1; y < d.y - 1; ++y)
        for (int x = 1; x < d.x - 1; ++x) {
          const std::size_t i = z * sz + y * sy + x;
          const Element& s = old[i];
          if (s.state != State::kSeen || !s.has_normal()) continue;
          const Vec3f n = normalized(s.normal());
          for (int zm = -1; zm <= 1; ++zm)
            for (int ym = -1; ym <= 1; ++ym)
              for (int xm = -1; xm <= 1; ++xm) {
                const std::size_t t =
                    i + zm * static_cast<std::ptrdiff_t>(sz) + ym * static_cast<std::ptrdiff_t>(sy) + xm;
                if (old[t].state == State::kSeen) continue;
                const float dp = dot(normalized(Vec3f{float(xm), float(ym), float(zm)}), n);
                if (std::abs(dp) < limit) {
                  changed += buffer[t].state != State::kSeen;
                  buffer[t] = s;
                }
              }
        }
    return changed;
  }
  const bool erode = op == Operator::kErode || op == Operator::kErodeAll;
  const bool all = op == Operator::kErodeAll || op == Operator::kDilateAll;
  auto from = [&](State s) { return erode ? (s == State::kUnseen || (all && s == State::kSeen)) : s == State::kEmpty; };
  auto trigger = [&](State s) {
    return erode ? s == State::kEmpty : (s == State::kUnseen || (all && s == State::kSeen));
  };
  const Element to = erode ? Element::empty() : Element::unseen();
  for (int z = 1; z < d.z - 1; ++z)
    for (int y = 1; y < d.y - 1; ++y)
      for (int x = 1; x < d.x - 1; ++x) {
        const std::size_t i = z * sz + y * sy + x;
        if (!from(old[i].state)) continue;
        if (trigger(old[i - sx].state) || trigger(old[i + sx].state) || trigger(old[i - sy].state) ||
            trigger(old[i + sy].state) || trigger(old[i - sz].state) || trigger(old[i + sz].state)) {
          buffer[i] = to;
          ++changed;
        }
      }
  return changed;
}

void BM_Sweep(benchmark::State& state) {
  const auto op = static_cast<Operator>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  state.SetLabel(std::string(ops::operator_name(op)));
  ops::SweepResult last;
  for (auto _ : state) {
    state.PauseTiming();
    volume::Volume vol = sphere();
    state.ResumeTiming();
    last = ops::sweep(vol, op, {.threads = threads});
    benchmark::DoNotOptimize(last.voxels_changed);
  }
  const Dims d = sphere().dims();
  state.counters["voxels_per_s"] =
      benchmark::Counter(static_cast<double>(d.count()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["changed"] = static_cast<double>(last.voxels_changed);
  state.counters["lines_skipped"] = static_cast<double>(last.lines_skipped) / static_cast<double>(last.lines_visited);
  state.counters["decodes_per_line"] =
      static_cast<double>(last.lines_decoded) / static_cast<double>(last.lines_visited);
  state.counters["peak_rss_bytes"] = peak_rss_bytes();
}

void BM_DenseSweep(benchmark::State& state) {
  const auto op = static_cast<Operator>(state.range(0));
  state.SetLabel(std::string(ops::operator_name(op)) + " dense");
  const std::vector<Element>& old = dense_sphere();
  std::vector<Element> buffer;
  std::int64_t changed = 0;
  for (auto _ : state) changed = dense_sweep(old, buffer, sphere().dims(), op);
  state.counters["voxels_per_s"] =
      benchmark::Counter(static_cast<double>(sphere().dims().count()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["changed"] = static_cast<double>(changed);
  state.counters["peak_rss_bytes"] = peak_rss_bytes();
}

void operators(benchmark::internal::Benchmark* b, bool with_threads) {
  for (Operator op :
       {Operator::kErode, Operator::kDilate, Operator::kExpand, Operator::kErodeAll, Operator::kDilateAll}) {
    if (with_threads) {
      for (int threads : {1, 2}) b->Args({static_cast<int>(op), threads});
    } else {
      b->Args({static_cast<int>(op)});
    }
  }
}

// Diffusion (a solve, not a sweep) in a box of the sphere's band, edge
// `range(0)` voxels, reach `range(1)`: unknowns solved per second.
void BM_Diffuse(benchmark::State& state) {
  const Dims d = sphere().dims();
  const int edge = static_cast<int>(state.range(0)), reach = static_cast<int>(state.range(1));
  // A box on the shell, where the band crosses it (the sphere's centre at the volume's).
  const int x0 = d.x / 2 - edge / 2, y0 = d.y / 2 - edge / 2, z0 = d.z - 1 - edge - 8;
  const Box box{x0, x0 + edge - 1, y0, y0 + edge - 1, z0, z0 + edge - 1};
  ops::DiffuseResult last;
  for (auto _ : state) {
    state.PauseTiming();
    volume::Volume vol = sphere();
    state.ResumeTiming();
    last = ops::diffuse(vol, {.reach = reach, .box = box});
    benchmark::DoNotOptimize(last.voxels_changed);
  }
  state.counters["unknowns"] = static_cast<double>(last.unknowns);
  state.counters["unknowns_per_s"] =
      benchmark::Counter(static_cast<double>(last.unknowns), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["iterations"] = last.iterations;
  state.counters["peak_rss_bytes"] = peak_rss_bytes();
}

BENCHMARK(BM_Sweep)->Apply([](auto* b) { operators(b, true); }) -> Unit(benchmark::kMillisecond) -> UseRealTime();
BENCHMARK(BM_Diffuse)->ArgNames({"box", "reach"})->ArgsProduct({{64, 128}, {4, 16}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DenseSweep)->Apply([](auto* b) { operators(b, false); }) -> Unit(benchmark::kMillisecond) -> Iterations(2);

}  // namespace
}  // namespace holefill::bench

BENCHMARK_MAIN();
