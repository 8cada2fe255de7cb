#pragma once
// Shared by the benchmark programs: peak resident memory of the process,
// reported as a benchmark counter next to the throughput.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

namespace holefill::bench {

// Peak resident set size of this process so far, in bytes.
inline double peak_rss_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) * 1024.0;  // ru_maxrss is in KiB on Linux
}

// The counters of a contouring benchmark: triangles made per iteration,
// triangles and voxels per second over all iterations, and peak memory.
inline void report_contouring(benchmark::State& state, double triangles, double voxels) {
  const double iterations = static_cast<double>(state.iterations());
  state.counters["triangles"] = triangles;
  state.counters["triangles_per_s"] = benchmark::Counter(triangles * iterations, benchmark::Counter::kIsRate);
  state.counters["voxels_per_s"] = benchmark::Counter(voxels * iterations, benchmark::Counter::kIsRate);
  state.counters["peak_rss_MiB"] = peak_rss_bytes() / (1024.0 * 1024.0);
}

}  // namespace holefill::bench
