// Simple points of the (6+, 18) pair and the local Euler characteristic of
// the marching-cubes surface, on 27-bit neighbourhood masks with
// precomputed adjacency masks: a test is a few dozen bit operations, with
// no table of 2^26 entries, and each thread remembers its recent answers.
#include <array>
#include <bit>
#include <cassert>
#include <cstdlib>
#include <memory>

#include "handles/handles.h"
#include "mesh/mesh.h"

namespace holefill::handles {
namespace {

struct Tables {
  std::array<Cube, 27> adjacent6{};   // 6-neighbours of each position, within the cube
  std::array<Cube, 27> adjacent18{};  // 18-neighbours of each position, within the cube
  Cube n6 = 0, n18 = 0, n26 = 0;      // the neighbourhoods of the centre (centre excluded)

  Tables() {
    for (int a = 0; a < 27; ++a) {
      const int ax = a % 3 - 1, ay = a / 3 % 3 - 1, az = a / 9 - 1;
      const int la = std::abs(ax) + std::abs(ay) + std::abs(az);
      if (la == 1) n6 |= Cube{1} << a;
      if (la >= 1 && la <= 2) n18 |= Cube{1} << a;
      if (la >= 1) n26 |= Cube{1} << a;
      for (int b = 0; b < 27; ++b) {
        const int dx = std::abs(b % 3 - 1 - ax), dy = std::abs(b / 3 % 3 - 1 - ay), dz = std::abs(b / 9 - 1 - az);
        const int l1 = dx + dy + dz, linf = std::max(dx, std::max(dy, dz));
        if (l1 == 1) adjacent6[a] |= Cube{1} << b;
        if (linf == 1 && l1 <= 2) adjacent18[a] |= Cube{1} << b;
      }
    }
  }
};

const Tables& tables() {
  static const Tables t;
  return t;
}

Cube dilate(Cube set, const std::array<Cube, 27>& adjacent) {
  Cube out = set;
  for (Cube s = set; s; s &= s - 1) out |= adjacent[std::countr_zero(s)];
  return out;
}

// Number of components of `set` under `adjacent`, stopping at two.
int components(Cube set, const std::array<Cube, 27>& adjacent) {
  int count = 0;
  while (set) {
    Cube component = set & (~set + 1);  // lowest bit
    Cube frontier = component;
    while (frontier) {
      const int b = std::countr_zero(frontier);
      frontier &= frontier - 1;
      const Cube grown = adjacent[b] & set & ~component;
      component |= grown;
      frontier |= grown;
    }
    set &= ~component;
    if (++count > 1) return count;
  }
  return count;
}

bool is_simple_uncached(Cube cube) {
  // Bertrand's topological numbers for the pair (6+, 18): the geodesic
  // neighbourhoods N_6^3 of the inside and N_18^2 of the outside must each
  // hold exactly one component.
  const Tables& t = tables();
  const Cube inside = cube & t.n26, outside = ~cube & t.n26;
  Cube g6 = inside & t.n6;
  for (int step = 1; step < 3; ++step) g6 = dilate(g6, t.adjacent6) & inside;
  if (components(g6, t.adjacent6) != 1) return false;
  Cube g18 = outside & t.n18;
  g18 = dilate(g18, t.adjacent18) & outside;
  return components(g18, t.adjacent18) == 1;
}

}  // namespace

bool is_simple(Cube cube) {
  // Thinning asks about the same few neighbourhoods again and again (a
  // smooth surface has few shapes): a direct-mapped cache per thread of
  // each neighbourhood's answer, the key with its answer in one word.
  constexpr std::size_t kSlots = std::size_t{1} << 16;
  constexpr std::uint32_t kValid = 1u << 27, kSimple = 1u << 28;
  thread_local std::unique_ptr<std::uint32_t[]> cache;
  if (!cache) cache = std::make_unique<std::uint32_t[]>(kSlots);
  const std::uint32_t key = (cube & tables().n26) | kValid;
  std::uint32_t& slot = cache[(key * 0x9E3779B1u) >> 16];
  if ((slot & ~kSimple) == key) return slot & kSimple;
  const bool simple = is_simple_uncached(cube);
  slot = key | (simple ? kSimple : 0);
  return simple;
}

int euler_change(Cube cube) {
  // The eight marching cubes around the centre voxel, before and after.
  const auto& table = mesh::cube_euler_x4();
  int x4 = 0;
  for (int c = 0; c < 8; ++c) {
    const int cx = (c & 1) - 1, cy = ((c >> 1) & 1) - 1, cz = ((c >> 2) & 1) - 1;
    int mask = 0, centre = 0;
    for (int k = 0; k < 8; ++k) {
      const int dx = cx + (k & 1), dy = cy + ((k >> 1) & 1), dz = cz + ((k >> 2) & 1);
      if (dx == 0 && dy == 0 && dz == 0)
        centre = 1 << k;
      else if (cube >> cube_bit(dx, dy, dz) & 1)
        mask |= 1 << k;
    }
    x4 += table[mask | centre] - table[mask];
  }
  assert(x4 % 8 == 0);
  return x4 / 8;
}

}  // namespace holefill::handles
