#pragma once
// Hand-made VRIP volumes (.vri) for tests: the bytes of a header and
// scanlines of runs, big-endian as VRIP writes them (docs/formats.md).
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

namespace holefill::test {

struct VriRun {
  bool varying = false;
  std::uint16_t length = 0;
  // One (value, weight) for a constant run, `length` of them for a varying one.
  std::vector<std::array<std::uint16_t, 2>> elements;
};

struct VriFile {
  std::int32_t xdim = 0, ydim = 0, zdim = 0, axis = 2, flip = 0;
  float origin[3] = {0, 0, 0};
  float resolution = 0.0005f;
  std::vector<std::vector<VriRun>> lines;  // ydim * zdim, z outer
  // Header counts; negative = computed from `lines`.
  std::int64_t run_bytes = -1, element_bytes = -1;

  std::vector<char> bytes() const {
    std::vector<char> out;
    auto u16 = [&](std::uint16_t v) {
      out.push_back(static_cast<char>(v >> 8));
      out.push_back(static_cast<char>(v & 0xFF));
    };
    auto u32 = [&](std::uint32_t v) {
      for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<char>((v >> s) & 0xFF));
    };
    auto f32 = [&](float f) {
      std::uint32_t b = 0;
      std::memcpy(&b, &f, 4);
      u32(b);
    };
    std::int64_t codes = 0, elements = 0;
    for (const auto& line : lines) {
      codes += 2 * static_cast<std::int64_t>(line.size() + 1);
      for (const auto& r : line) elements += 4 * static_cast<std::int64_t>(r.elements.size());
    }
    u32(static_cast<std::uint32_t>(xdim));
    u32(static_cast<std::uint32_t>(ydim));
    u32(static_cast<std::uint32_t>(zdim));
    u32(static_cast<std::uint32_t>(axis));
    u32(static_cast<std::uint32_t>(flip));
    for (float o : origin) f32(o);
    f32(resolution);
    u32(static_cast<std::uint32_t>(run_bytes < 0 ? codes : run_bytes));
    u32(static_cast<std::uint32_t>(element_bytes < 0 ? elements : element_bytes));
    for (const auto& line : lines) {
      for (const auto& r : line) {
        u16(static_cast<std::uint16_t>(r.length | (r.varying ? 0x8000 : 0)));
        for (const auto& e : r.elements) {
          u16(e[0]);
          u16(e[1]);
        }
      }
      u16(0xFFFF);
    }
    return out;
  }
};

// A 4 x 2 x 2 volume: line (0,0) UNSEEN, line (1,0) EMPTY, line (0,1) a
// varying run of four SEEN voxels (value 0, 16384, 49152, 65535 with weights
// 255, 510, 0x8000 (false data), 765), line (1,1) EMPTY x2, then two
// weight-0 voxels of values 32767 (EMPTY) and 32768 (UNSEEN).
inline VriFile tiny_vri() {
  VriFile f;
  f.xdim = 4;
  f.ydim = 2;
  f.zdim = 2;
  f.origin[0] = -0.125f;
  f.origin[1] = 0.25f;
  f.origin[2] = 1.5f;
  f.resolution = 0.5f;
  f.lines = {
      {{false, 4, {{65535, 0}}}},
      {{false, 4, {{0, 0}}}},
      {{true, 4, {{0, 255}, {16384, 510}, {49152, 0x8000}, {65535, 765}}}},
      {{false, 2, {{0, 0}}}, {false, 1, {{32767, 0}}}, {false, 1, {{32768, 0}}}},
  };
  return f;
}

}  // namespace holefill::test
