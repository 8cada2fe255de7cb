// libFuzzer target for the .conf parser behind read_conf (scan::parse_conf).
// InputError is the expected outcome for bad input; anything else (a crash,
// a sanitizer report, another exception, an inconsistent result) is a
// finding.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "scan/scan.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* bytes, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(bytes), size);
  try {
    const auto entries = holefill::scan::parse_conf(text, "fuzz.conf", "/fuzz");
    // What parse_conf promises: one entry per bmesh line, in order, each with
    // a finite translation and a unit quaternion.
    int lines = 1;
    for (char c : text) lines += c == '\n';
    int last_line = 0;
    for (const auto& e : entries) {
      if (e.line <= last_line || e.line > lines) __builtin_trap();
      last_line = e.line;
      if (e.file.empty()) __builtin_trap();
      const auto& x = e.to_world;
      if (!std::isfinite(x.t.x) || !std::isfinite(x.t.y) || !std::isfinite(x.t.z)) __builtin_trap();
      const double qn =
          double{x.q[0]} * x.q[0] + double{x.q[1]} * x.q[1] + double{x.q[2]} * x.q[2] + double{x.q[3]} * x.q[3];
      if (!(std::abs(qn - 1) < 1e-4)) __builtin_trap();
      const holefill::Vec3f p = x.to_world({1, 2, 3});
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) __builtin_trap();
    }
  } catch (const holefill::InputError&) {
    // Rejected input: the expected outcome.
  }
  return 0;
}
