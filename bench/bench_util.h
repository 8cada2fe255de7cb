#pragma once
// Shared by the benchmark programs: peak resident memory of the process,
// reported as a benchmark counter next to the throughput.
#include <sys/resource.h>

namespace holefill::bench {

// Peak resident set size of this process so far, in bytes.
inline double peak_rss_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) * 1024.0;  // ru_maxrss is in KiB on Linux
}

}  // namespace holefill::bench
