#pragma once
// Random volumes with realistic structure for tests: a few blobs, each an
// UNSEEN inside with (usually) a SEEN shell carrying normals, in EMPTY space,
// plus isolated noise voxels of random states. Fixed seeds give fixed volumes.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "volume/volume.h"

namespace holefill::test {

inline volume::Element random_seen(std::mt19937& rng, Vec3f normal) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const int kind = static_cast<int>(rng() % 8);
  if (kind == 0) normal = {};                        // no normal
  if (kind == 1) normal = {u(rng), u(rng), u(rng)};  // a wild one
  if (kind == 2) normal = {0, 0, 1};                 // axis-aligned
  return volume::Element::seen(u(rng) * 3.0f, 0.5f + 10.0f * (u(rng) + 1.0f), normal);
}

// A volume of `dims` voxels; `noise` is the probability of a random voxel.
inline volume::Volume random_volume(Dims dims, std::uint32_t seed, double noise = 0.02) {
  using volume::Element;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  struct Blob {
    Vec3f centre;
    float radius;
    bool has_shell;
  };
  std::vector<Blob> blobs(2 + rng() % 4);
  const float size = static_cast<float>(std::min({dims.x, dims.y, dims.z}));
  for (Blob& b : blobs) {
    b.centre = {u01(rng) * dims.x, u01(rng) * dims.y, u01(rng) * dims.z};
    b.radius = 1.0f + u01(rng) * size * 0.5f;
    b.has_shell = rng() % 4 != 0;
  }
  volume::Volume vol(dims, 0.001, {0.0, 0.0, 0.0}, Element::empty());
  std::vector<Element> line(static_cast<std::size_t>(dims.x));
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y) {
      for (int x = 0; x < dims.x; ++x) {
        Element e = Element::empty();
        const Vec3f p{static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)};
        for (const Blob& b : blobs) {
          const float d = norm(p - b.centre) - b.radius;
          if (d < -1.0f || (!b.has_shell && d < 0.0f)) {
            if (e.state != volume::State::kSeen) e = Element::unseen();
          } else if (b.has_shell && d <= 1.0f) {
            e = random_seen(rng, p - b.centre);
          }
        }
        if (u01(rng) < noise) {
          const int s = static_cast<int>(rng() % 3);
          e = s == 0 ? Element::empty() : (s == 1 ? Element::unseen() : random_seen(rng, {u01(rng), 0.3f, -0.5f}));
        }
        line[static_cast<std::size_t>(x)] = e;
      }
      vol.write_line(y, z, line);
    }
  return vol;
}

// All voxels of a volume, x fastest, then y, then z.
inline std::vector<volume::Element> dense_elements(const volume::Volume& vol) {
  const Dims d = vol.dims();
  std::vector<volume::Element> all(static_cast<std::size_t>(d.count()));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y)
      vol.read_line(y, z, std::span(all).subspan((static_cast<std::size_t>(z) * d.y + y) * d.x, d.x));
  return all;
}

}  // namespace holefill::test
