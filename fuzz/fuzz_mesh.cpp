// libFuzzer target for the OBJ, OFF and STL mesh readers: the first byte
// picks the reader (0 OBJ, 1 OFF, 2 STL, modulo 3), the rest is the file.
// holefill's own exceptions are the expected outcome for bad input;
// anything else (a crash, a sanitizer report, another exception, an index
// past the vertices) is a finding.
#include <cstddef>
#include <cstdint>
#include <span>

#include "io/io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* bytes, std::size_t size) {
  if (size == 0) return 0;
  constexpr holefill::io::MeshFormat kFormats[] = {holefill::io::MeshFormat::kObj, holefill::io::MeshFormat::kOff,
                                                   holefill::io::MeshFormat::kStl};
  const holefill::io::MeshFormat format = kFormats[bytes[0] % 3];
  const std::span<const char> input(reinterpret_cast<const char*>(bytes) + 1, size - 1);
  try {
    const holefill::Mesh mesh = holefill::io::parse_mesh(input, format, "fuzz");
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
