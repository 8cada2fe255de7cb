// .vdb against .hfv: file size and the time to write and to read one real
// volume. The volumes are the .hfv files named in $HOLEFILL_VDB_VOLUMES
// (separated by ':'), e.g. the bunny merged at 0.5 and 0.25 mm:
//
//   build/holefill merge data/bunny/scans/bun.conf --voxel 0.5mm -o /tmp/bunny_0.5.hfv
//   HOLEFILL_VDB_VOLUMES=/tmp/bunny_0.5.hfv build/bench/vdb/vdb_bench
//
// or, without it, the 512^3 sphere band of bench/volume. Each volume is read
// once, outside the timed loops; every benchmark writes to or reads from a
// file in the temporary folder (wall time: OpenVDB's prune and flood fill,
// and the reader, use all cores). Counters: file_MB, voxels_per_s and the
// process's peak memory. Not part of the tests.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bench_util.h"
#include "vdb/vdb.h"
#include "volume/sphere_volume.h"
#include "volume/volume.h"

namespace holefill::bench {
namespace {

namespace fs = std::filesystem;

struct Format {
  std::string name;  // in the benchmark's name
  std::string extension;
  bool is_vdb = false;
  vdb::VdbOptions options;
};

const std::vector<Format>& formats() {
  static const std::vector<Format> all = {
      {"hfv", ".hfv", false, {}},
      {"vdb_blosc", ".vdb", true, {.compression = vdb::Compression::kBlosc}},
      {"vdb_zip", ".vdb", true, {.compression = vdb::Compression::kZip}},
      {"vdb_blosc_half", ".vdb", true, {.compression = vdb::Compression::kBlosc, .half_float = true}},
  };
  return all;
}

void write(const volume::Volume& vol, const fs::path& path, const Format& format) {
  if (format.is_vdb)
    vdb::write_vdb(vol, path, format.options);
  else
    volume::write_volume(vol, path);
}

volume::Volume read(const fs::path& path, const Format& format) {
  return format.is_vdb ? vdb::read_vdb(path) : volume::read_volume(path);
}

void report(benchmark::State& state, const volume::Volume& vol, const fs::path& path) {
  state.counters["file_MB"] = static_cast<double>(fs::file_size(path)) / 1e6;
  state.counters["voxels_per_s"] =
      benchmark::Counter(static_cast<double>(vol.dims().count()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["peak_rss_MiB"] = peak_rss_bytes() / (1024.0 * 1024.0);
}

void register_volume(const std::string& label, std::shared_ptr<const volume::Volume> vol) {
  for (const Format& format : formats()) {
    const fs::path path = fs::temp_directory_path() / ("holefill_vdb_bench_" + label + format.extension);
    benchmark::RegisterBenchmark(("Write/" + format.name + "/" + label).c_str(),
                                 [vol, path, format](benchmark::State& state) {
                                   for (auto _ : state) write(*vol, path, format);
                                   report(state, *vol, path);
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("Read/" + format.name + "/" + label).c_str(),
                                 [vol, path, format](benchmark::State& state) {
                                   write(*vol, path, format);
                                   for (auto _ : state) benchmark::DoNotOptimize(read(path, format).dims());
                                   report(state, *vol, path);
                                   fs::remove(path);
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

}  // namespace
}  // namespace holefill::bench

int main(int argc, char** argv) {
  using namespace holefill;
  const char* list = std::getenv("HOLEFILL_VDB_VOLUMES");
  if (list == nullptr || *list == '\0') {
    bench::register_volume("sphere512", std::make_shared<const volume::Volume>(bench::sphere_volume()));
  } else {
    std::string text = list;
    for (std::size_t begin = 0; begin <= text.size();) {
      const std::size_t end = std::min(text.find(':', begin), text.size());
      const std::string path = text.substr(begin, end - begin);
      if (!path.empty())
        bench::register_volume(std::filesystem::path(path).stem().string(),
                               std::make_shared<const volume::Volume>(volume::read_volume(path)));
      begin = end + 1;
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
