// libFuzzer target for the OpenVDB reader (parse_vdb): holefill's scan of
// the file, then OpenVDB's parse of what the scan let through, then the
// volume built from the grids. holefill's own exceptions are the expected
// outcome for bad input; anything else (a crash, a sanitizer report,
// another exception, an inconsistent result) is a finding.
#include <cstddef>
#include <cstdint>
#include <span>

#include "vdb/vdb.h"
#include "volume/volume.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* bytes, std::size_t size) {
  const std::span<const char> input(reinterpret_cast<const char*>(bytes), size);
  try {
    // The limit bounds the work too: a 12 kB file can describe 4000^3
    // voxels, whose lines take seconds to build (under ASan, past the
    // fuzzer's timeout) within a limit of a gigabyte.
    const holefill::volume::Volume volume =
        holefill::vdb::parse_vdb(input, "fuzz.vdb", {.max_memory_bytes = std::uint64_t{64} << 20});
    const holefill::volume::VolumeStats stats = holefill::volume::volume_stats(volume);
    if (stats.empty + stats.unseen + stats.seen != volume.dims().count()) __builtin_trap();
  } catch (const holefill::InputError&) {
  } catch (const holefill::IoError&) {
  } catch (const holefill::ResourceError&) {
  }
  return 0;
}
