// find_holes against a dense reference on random volumes, and on a sphere
// scanned with two caps that returned no data: two holes, where the caps are,
// as large as their lids.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>
#include <vector>

#include "fill/fill.h"
#include "merge/merge.h"
#include "scan/scan.h"
#include "shapes/shapes.h"

namespace holefill::fill {
namespace {

using volume::Element;
using volume::State;

// The reference: a dense array, surface voxels found one by one, components
// by breadth-first search over the 26 neighbours.
std::vector<Hole> dense_holes(const std::vector<State>& s, Dims d) {
  const auto at = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= d.x || y >= d.y || z >= d.z) return State::kEmpty;
    return s[(static_cast<std::size_t>(z) * d.y + y) * d.x + x];
  };
  const auto faces = [&](int x, int y, int z) {
    return (at(x - 1, y, z) == State::kEmpty) + (at(x + 1, y, z) == State::kEmpty) +
           (at(x, y - 1, z) == State::kEmpty) + (at(x, y + 1, z) == State::kEmpty) +
           (at(x, y, z - 1) == State::kEmpty) + (at(x, y, z + 1) == State::kEmpty);
  };
  const auto surface = [&](int x, int y, int z) { return at(x, y, z) == State::kUnseen && faces(x, y, z) > 0; };
  std::vector<bool> seen(s.size(), false);
  std::vector<Hole> holes;
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y)
      for (int x = 0; x < d.x; ++x) {
        const std::size_t i = (static_cast<std::size_t>(z) * d.y + y) * d.x + x;
        if (seen[i] || !surface(x, y, z)) continue;
        Hole h;
        h.box = {x, x, y, y, z, z};
        std::vector<std::array<int, 3>> queue{{x, y, z}};
        seen[i] = true;
        for (std::size_t q = 0; q < queue.size(); ++q) {
          const auto [cx, cy, cz] = queue[q];
          ++h.voxels;
          h.faces += faces(cx, cy, cz);
          h.box = {std::min(h.box.x0, cx), std::max(h.box.x1, cx), std::min(h.box.y0, cy),
                   std::max(h.box.y1, cy), std::min(h.box.z0, cz), std::max(h.box.z1, cz)};
          bool rim = false;
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const int nx = cx + dx, ny = cy + dy, nz = cz + dz;
                rim = rim || at(nx, ny, nz) == State::kSeen;
                if (!surface(nx, ny, nz)) continue;
                const std::size_t n = (static_cast<std::size_t>(nz) * d.y + ny) * d.x + nx;
                if (!seen[n]) {
                  seen[n] = true;
                  queue.push_back({nx, ny, nz});
                }
              }
          h.rim_voxels += rim;
        }
        holes.push_back(h);
      }
  return holes;
}

auto key(const Hole& h) {
  return std::tuple(h.faces, h.voxels, h.rim_voxels, h.box.x0, h.box.x1, h.box.y0, h.box.y1, h.box.z0, h.box.z1);
}

TEST(FindHoles, EqualsTheDenseReferenceOnRandomVolumes) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const Dims d{5 + trial % 7, 4 + trial % 5, 3 + trial % 6};
    volume::Volume v(d, 0.5, {1.0, -2.0, 0.5});
    std::vector<State> states(static_cast<std::size_t>(d.count()));
    std::discrete_distribution<int> pick({3, 5, 2});  // EMPTY, UNSEEN, SEEN
    std::vector<Element> line(static_cast<std::size_t>(d.x));
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y) {
        for (int x = 0; x < d.x; ++x) {
          const auto s = static_cast<State>(pick(rng));
          states[(static_cast<std::size_t>(z) * d.y + y) * d.x + x] = s;
          line[x] = s == State::kEmpty    ? Element::empty()
                    : s == State::kUnseen ? Element::unseen()
                                          : Element::seen(0.5f, 1.0f, {0, 0, 1});
        }
        v.write_line(y, z, line);
      }
    std::vector<Hole> got = find_holes(v), want = dense_holes(states, d);
    ASSERT_EQ(got.size(), want.size()) << "trial " << trial;
    for (std::size_t k = 0; k + 1 < got.size(); ++k) EXPECT_GE(got[k].faces, got[k + 1].faces);
    for (std::size_t k = 0; k < got.size(); ++k) {
      EXPECT_EQ(got[k].id, static_cast<int>(k));
      EXPECT_NEAR(got[k].area_m2, 0.25 * static_cast<double>(got[k].faces), 1e-9);
      EXPECT_FLOAT_EQ(got[k].box_m[0].x, static_cast<float>(1.0 + 0.5 * got[k].box.x0));
      EXPECT_FLOAT_EQ(got[k].box_m[1].z, static_cast<float>(0.5 + 0.5 * got[k].box.z1));
    }
    std::sort(got.begin(), got.end(), [](const Hole& a, const Hole& b) { return key(a) < key(b); });
    std::sort(want.begin(), want.end(), [](const Hole& a, const Hole& b) { return key(a) < key(b); });
    for (std::size_t k = 0; k < got.size(); ++k) EXPECT_EQ(key(got[k]), key(want[k])) << "trial " << trial;
  }
}

// A sphere of radius 35 mm, its top (40 degrees about +y) and a side patch
// (20 degrees about +x) returning no data, merged at 1 mm and cut.
std::vector<Hole> holes_of_capped_sphere(bool caps) {
  constexpr float kRadius = 0.035f;
  const Mesh mesh = shapes::shape_mesh({.kind = shapes::Kind::kSphere, .scale = kRadius}, 0.0007f);
  scan::SimOptions sim{.views = 16, .spacing_m = 0.0005f};
  if (caps)
    sim.no_data_caps = {{.direction = {0, 1, 0}, .half_angle_deg = 40}, {.direction = {1, 0, 0}, .half_angle_deg = 20}};
  std::vector<scan::AlignedScan> scans;
  for (const scan::SimulatedScan& s : scan::simulate(mesh, sim)) {
    scan::AlignedScan a{.scan = s.scan, .to_world = s.to_world, .mesh = {}};
    a.mesh = scan::triangulate(a.scan);
    scans.push_back(std::move(a));
  }
  volume::Volume v = merge::merge_scans(scans, {.voxel_size_m = 0.001, .ramp_voxels = 3, .carve_margin_voxels = 1});
  fill_mincut(v);
  std::vector<Hole> holes = find_holes(v);
  // Single voxels where the SEEN band's edge meets carved space are not holes.
  std::erase_if(holes, [](const Hole& h) { return h.faces < 10; });
  return holes;
}

TEST(FindHoles, CappedSphereHasTwoHolesWhereTheCapsAreAsLargeAsTheirLids) {
  EXPECT_TRUE(holes_of_capped_sphere(false).empty());
  const std::vector<Hole> holes = holes_of_capped_sphere(true);
  ASSERT_EQ(holes.size(), 2u);
  const float r = 0.035f;
  const struct {
    Vec3f direction;
    float half_angle_deg;
  } caps[2] = {{{0, 1, 0}, 40}, {{1, 0, 0}, 20}};
  for (int k = 0; k < 2; ++k) {
    const Hole& h = holes[k];
    EXPECT_GT(h.rim_voxels, 0);
    // The lid is a flat disk across the cap's circle, r cos(angle) from the centre.
    const float angle = caps[k].half_angle_deg * 3.14159265f / 180;
    EXPECT_GT(dot(normalized(h.center_m), caps[k].direction), std::cos(5 * 3.14159265f / 180)) << k;
    EXPECT_NEAR(norm(h.center_m), r * std::cos(angle), 0.0025) << k;
    const double disk = 3.14159265 * std::pow(r * std::sin(angle), 2);
    EXPECT_NEAR(h.area_m2, disk, 0.25 * disk) << k;
  }
}

}  // namespace
}  // namespace holefill::fill
