#pragma once
// The field both contouring benchmarks run on: a bumpy sphere filling most
// of an n^3 grid, built once per size outside the timed loops.
#include <cmath>
#include <cstddef>
#include <map>
#include <vector>

namespace holefill::bench {

// Signed distance to a sphere of radius 0.4 n, plus bumps of 0.03 n: a
// smooth surface of many millions of triangles at 512^3.
inline const std::vector<float>& bumpy_sphere_field(int n) {
  static std::map<int, std::vector<float>> cache;
  auto& values = cache[n];
  if (!values.empty()) return values;
  values.resize(static_cast<std::size_t>(n) * n * n);
  const float c = 0.5f * static_cast<float>(n - 1);
  const float radius = 0.4f * static_cast<float>(n);
  const float bump = 0.03f * static_cast<float>(n);
  const float k = 24.0f / static_cast<float>(n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const float dx = static_cast<float>(x) - c, dy = static_cast<float>(y) - c, dz = static_cast<float>(z) - c;
        const float d = std::sqrt(dx * dx + dy * dy + dz * dz) - radius;
        values[(static_cast<std::size_t>(z) * n + y) * n + x] =
            d + bump * std::sin(k * dx) * std::sin(k * dy) * std::sin(k * dz);
      }
  return values;
}

}  // namespace holefill::bench
