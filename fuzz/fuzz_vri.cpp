// libFuzzer target for the VRIP volume reader (parse_vri). holefill's own
// exceptions are the expected outcome for bad input; anything else (a crash,
// a sanitizer report, another exception, an inconsistent result) is a
// finding.
#include <cstddef>
#include <cstdint>
#include <span>

#include "volume/volume.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* bytes, std::size_t size) {
  const std::span<const char> input(reinterpret_cast<const char*>(bytes), size);
  try {
    const holefill::volume::Volume volume = holefill::volume::parse_vri(input, "fuzz.vri");
    const holefill::volume::VolumeStats stats = holefill::volume::volume_stats(volume);
    if (stats.empty + stats.unseen + stats.seen != volume.dims().count()) __builtin_trap();
  } catch (const holefill::InputError&) {
  } catch (const holefill::IoError&) {
  } catch (const holefill::NumericError&) {
  }
  return 0;
}
