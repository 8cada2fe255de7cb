// libFuzzer target for the PLY reader: parse_ply, then mesh_from_ply on
// whatever parsed. holefill's own exceptions are the expected outcome for
// bad input; anything else (a crash, a sanitizer report, another exception,
// an inconsistent result) is a finding.
#include <cstddef>
#include <cstdint>
#include <span>

#include "io/io.h"

namespace {

// What parse_ply promises about its result, checked so that a silent logic
// error shows up as a crash.
void check_consistent(const holefill::io::PlyData& data) {
  for (const auto& element : data.elements) {
    for (const auto& property : element.properties) {
      const bool ok = property.is_list
                          ? property.offsets.size() == element.count + 1 && property.offsets.front() == 0 &&
                                property.offsets.back() == property.values.size()
                          : property.values.size() == element.count && property.offsets.empty();
      if (!ok) __builtin_trap();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* bytes, std::size_t size) {
  const std::span<const char> input(reinterpret_cast<const char*>(bytes), size);
  try {
    const holefill::io::PlyData data = holefill::io::parse_ply(input, "fuzz.ply");
    check_consistent(data);
    const holefill::Mesh mesh = holefill::io::mesh_from_ply(data, "fuzz.ply");
    for (const auto& triangle : mesh.triangles) {
      for (const auto v : triangle) {
        if (v >= mesh.vertex_count()) __builtin_trap();
      }
    }
  } catch (const holefill::InputError&) {
  } catch (const holefill::IoError&) {
  } catch (const holefill::NumericError&) {
  }
  return 0;
}
