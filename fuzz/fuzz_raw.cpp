// libFuzzer target for the raw importer (volume::import_raw). The first four
// bytes choose the grid's x and y (1..16) and which of the optional files
// exist; the rest is cut into the files at the sizes that grid implies (z
// from what is there), the last one short when the bytes run out, so that
// both well-sized and damaged inputs are explored. InputError is the
// expected outcome for bad input; anything else is a finding.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "volume/volume.h"

namespace {

std::filesystem::path scratch(const char* name) {
  const std::filesystem::path shm = "/dev/shm";
  const auto dir = std::filesystem::is_directory(shm) ? shm : std::filesystem::temp_directory_path();
  return dir / ("holefill_fuzz_raw_" + std::to_string(::getpid()) + "_" + name);
}

void write(const std::filesystem::path& path, const std::uint8_t* bytes, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes), static_cast<std::streamsize>(size));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* bytes, std::size_t size) {
  using namespace holefill;
  if (size < 4) return 0;
  const int x = 1 + bytes[0] % 16, y = 1 + bytes[1] % 16;
  const unsigned files = bytes[2];
  const bool distance = files & 1, weight = files & 2, normals = files & 4;
  const std::uint8_t* p = bytes + 4;
  std::size_t left = size - 4;
  const std::size_t per_voxel = 1 + (distance ? 4 : 0) + (weight ? 4 : 0) + (normals ? 12 : 0);
  const int z = static_cast<int>(std::clamp<std::size_t>(left / (per_voxel * x * y), 1, 64)) - (bytes[3] & 1);
  const std::size_t n = static_cast<std::size_t>(x) * y * std::max(z, 1);
  auto take = [&](const std::filesystem::path& path, std::size_t want) {
    const std::size_t got = std::min(want, left);
    write(path, p, got);
    p += got;
    left -= got;
  };
  volume::RawFiles raw{.states = scratch("states")};
  take(raw.states, n);
  if (distance) take(*(raw.distance = scratch("distance")), 4 * n);
  if (weight) take(*(raw.weight = scratch("weight")), 4 * n);
  if (normals) take(*(raw.normals = scratch("normals")), 12 * n);
  try {
    const volume::Volume vol = volume::import_raw(raw, {x, y, std::max(z, 1)}, 0.001, {0, 0, 0});
    // What the importer promises: the grid asked for, and the states of the
    // file (counts by state equal the file's).
    if (!(vol.dims() == Dims{x, y, std::max(z, 1)})) __builtin_trap();
    std::array<std::int64_t, 3> counts{};
    std::ifstream in(raw.states, std::ios::binary);
    for (std::size_t i = 0; i < n; ++i) ++counts[static_cast<std::uint8_t>(in.get())];
    const volume::VolumeStats stats = volume::volume_stats(vol);
    if (stats.empty != counts[0] || stats.unseen != counts[1] || stats.seen != counts[2]) __builtin_trap();
  } catch (const InputError&) {
    // Rejected input: the expected outcome.
  }
  return 0;
}
