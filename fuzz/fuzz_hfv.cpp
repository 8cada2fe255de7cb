// libFuzzer target for the .hfv reader (volume::read_volume). The input is
// written to a file (the reader's interface is a path) and read back.
// InputError is the expected outcome for bad input; anything else (a crash,
// a sanitizer report, another exception, a volume that breaks what the
// reader promises) is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "volume/volume.h"

namespace {

const std::filesystem::path& scratch_file() {
  static const std::filesystem::path path = [] {
    const std::filesystem::path shm = "/dev/shm";
    const auto dir = std::filesystem::is_directory(shm) ? shm : std::filesystem::temp_directory_path();
    return dir / ("holefill_fuzz_hfv_" + std::to_string(::getpid()) + ".hfv");
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* bytes, std::size_t size) {
  using namespace holefill;
  {
    std::ofstream out(scratch_file(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes), static_cast<std::streamsize>(size));
  }
  try {
    const volume::Volume vol = volume::read_volume(scratch_file());
    // What the reader promises: a grid fit for a volume, lines that hold
    // dims.x voxels each, counts that add up, and a file that writes back
    // to a volume equal line for line.
    const Dims d = vol.dims();
    if (!volume::grid_problem(d, vol.voxel_size_m(), vol.origin_m()).empty()) __builtin_trap();
    std::int64_t runs = 0;
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y) {
        const volume::EncodedLine& line = vol.encoded_line(y, z);
        if (line.voxel_count() != d.x) __builtin_trap();
        runs += line.run_count();
      }
    const volume::VolumeStats stats = volume::volume_stats(vol);
    if (stats.empty + stats.unseen + stats.seen != d.count() || stats.runs != runs) __builtin_trap();
    volume::write_volume(vol, scratch_file());
    const volume::Volume again = volume::read_volume(scratch_file());
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y)
        if (!(again.encoded_line(y, z) == vol.encoded_line(y, z))) __builtin_trap();
  } catch (const InputError&) {
    // Rejected input: the expected outcome.
  }
  return 0;
}
