#pragma once
// The benchmark volume: a sphere of radius 200 voxels in a 512^3 grid, SEEN
// in a band of +-3 voxels around its surface (distance, weight, radial
// normal), UNSEEN inside, EMPTY outside (carved), with random UNSEEN patches
// outside near the surface (occluded pockets) and random holes in the band
// (surface the scanner missed, UNSEEN). Fixed seed.
#include <cmath>
#include <random>
#include <vector>

#include "volume/volume.h"

namespace holefill::bench {

inline volume::Volume sphere_volume(int n = 512, float radius = 200.0f, float band = 3.0f) {
  using volume::Element;
  struct Ball {
    Vec3f c;
    float r;
  };
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const Vec3f centre{n / 2.0f, n / 2.0f, n / 2.0f};
  auto on_sphere = [&](float offset) {
    Vec3f dir{u(rng), u(rng), u(rng)};
    while (norm(dir) < 0.1f) dir = {u(rng), u(rng), u(rng)};
    return centre + normalized(dir) * (radius + offset);
  };
  std::vector<Ball> patches, holes;
  for (int i = 0; i < 150; ++i)
    patches.push_back({on_sphere(band + 2.0f + 6.0f * (u(rng) + 1.0f)), 2.0f + 2.0f * (u(rng) + 1.0f)});
  for (int i = 0; i < 40; ++i) holes.push_back({on_sphere(0.0f), 3.0f + 4.0f * (u(rng) + 1.0f)});

  volume::Volume vol({n, n, n}, 0.0005, {0.0, 0.0, 0.0}, Element::empty());
  std::vector<Element> line(static_cast<std::size_t>(n));
  std::vector<const Ball*> near_patches, near_holes;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y) {
      const float dy = y - centre.y, dz = z - centre.z;
      const float ryz2 = dy * dy + dz * dz;
      auto near = [&](const std::vector<Ball>& balls, std::vector<const Ball*>& out) {
        out.clear();
        for (const Ball& b : balls)
          if (std::abs(b.c.y - y) <= b.r && std::abs(b.c.z - z) <= b.r) out.push_back(&b);
      };
      near(patches, near_patches);
      near(holes, near_holes);
      const float outer = radius + band + 1.0f;
      if (ryz2 > outer * outer && near_patches.empty()) continue;  // stays EMPTY
      for (int x = 0; x < n; ++x) {
        const Vec3f p{static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)};
        const float r = norm(p - centre);
        const float d = r - radius;
        Element e = Element::empty();
        if (d < -band) {
          e = Element::unseen();
        } else if (d <= band) {
          e = Element::seen(d, 1.0f + 0.25f * (band - std::abs(d)), p - centre);
          for (const Ball* h : near_holes)
            if (norm(p - h->c) <= h->r) e = Element::unseen();
        } else {
          for (const Ball* b : near_patches)
            if (norm(p - b->c) <= b->r) e = Element::unseen();
        }
        line[static_cast<std::size_t>(x)] = e;
      }
      vol.write_line(y, z, line);
    }
  return vol;
}

}  // namespace holefill::bench
