// merge_scans on the real bunny (10 Cyberware scans, bundled) at a coarse
// 2 mm voxel: the SEEN band lies on the scans, has the bunny's size, and the
// carving leaves the body UNSEEN.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include "merge/merge.h"

namespace holefill::merge {
namespace {

using volume::Element;
using volume::State;

constexpr double kVoxel = 0.002;

class MergeBunny : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scans_ = new std::vector<scan::AlignedScan>(scan::load_scans(HOLEFILL_DATA_DIR "/bunny/scans/bun.conf"));
    volume_ = new volume::Volume(merge_scans(*scans_, {.voxel_size_m = kVoxel}));
  }
  static void TearDownTestSuite() {
    delete volume_;
    delete scans_;
  }
  static Vec3f centre_m(int i, int j, int k) {
    const auto o = volume_->origin_m();
    return {float(o[0] + kVoxel * i), float(o[1] + kVoxel * j), float(o[2] + kVoxel * k)};
  }
  static std::vector<scan::AlignedScan>* scans_;
  static volume::Volume* volume_;
};
std::vector<scan::AlignedScan>* MergeBunny::scans_ = nullptr;
volume::Volume* MergeBunny::volume_ = nullptr;

TEST_F(MergeBunny, SeenBandHasTheBunnysSize) {
  const volume::Volume& vol = *volume_;
  std::array<int, 3> lo{1 << 30, 1 << 30, 1 << 30}, hi{-1, -1, -1};
  std::vector<Element> buf(vol.dims().x);
  for (int k = 0; k < vol.dims().z; ++k)
    for (int j = 0; j < vol.dims().y; ++j) {
      vol.read_line(j, k, buf);
      for (int i = 0; i < vol.dims().x; ++i)
        if (buf[i].state == State::kSeen) {
          const int ijk[3] = {i, j, k};
          for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], ijk[a]);
            hi[a] = std::max(hi[a], ijk[a]);
          }
        }
    }
  // About 0.155 x 0.15 x 0.12 m, plus the ramp on either side.
  const double expected[3] = {0.155, 0.15, 0.12};
  for (int a = 0; a < 3; ++a) {
    const double extent = (hi[a] - lo[a]) * kVoxel;
    EXPECT_GT(extent, expected[a] - 0.01) << "axis " << a;
    EXPECT_LT(extent, expected[a] + 0.02) << "axis " << a;
  }
  const volume::VolumeStats stats = volume::volume_stats(vol);
  // The surface is about 0.057 m^2: some 14k voxel faces of 2 mm, times a
  // band a few voxels thick.
  EXPECT_GT(stats.seen, 40'000);
  EXPECT_LT(stats.seen, 150'000);
  EXPECT_GT(stats.empty, stats.seen);
  EXPECT_GT(stats.unseen, 0);
}

TEST_F(MergeBunny, ZeroCrossingLiesOnTheScans) {
  // Scan points (world) hashed into cells of 1 mm.
  constexpr float kCell = 0.001f;
  auto key = [](int x, int y, int z) {
    return (std::uint64_t(std::uint32_t(x + (1 << 20))) << 42) ^ (std::uint64_t(std::uint32_t(y + (1 << 20))) << 21) ^
           std::uint64_t(std::uint32_t(z + (1 << 20)));
  };
  std::unordered_map<std::uint64_t, std::vector<Vec3f>> cells;
  for (const scan::AlignedScan& s : *scans_)
    for (const Vec3f& p_scan : s.scan.points) {
      const Vec3f p = s.to_world.to_world(p_scan);
      cells[key(int(std::floor(p.x / kCell)), int(std::floor(p.y / kCell)), int(std::floor(p.z / kCell)))].push_back(p);
    }
  auto nearest = [&](Vec3f q) {
    float best = std::numeric_limits<float>::infinity();
    const int cx = int(std::floor(q.x / kCell)), cy = int(std::floor(q.y / kCell)), cz = int(std::floor(q.z / kCell));
    for (int dz = -2; dz <= 2; ++dz)
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const auto it = cells.find(key(cx + dx, cy + dy, cz + dz));
          if (it == cells.end()) continue;
          for (const Vec3f& p : it->second) best = std::min(best, norm(p - q));
        }
    return best;
  };
  const volume::Volume& vol = *volume_;
  std::vector<Element> buf(vol.dims().x);
  int near_zero = 0, within_1mm = 0, within_2mm = 0;
  for (int k = 0; k < vol.dims().z; ++k)
    for (int j = 0; j < vol.dims().y; ++j) {
      vol.read_line(j, k, buf);
      for (int i = 0; i < vol.dims().x; ++i) {
        if (buf[i].state != State::kSeen || std::fabs(buf[i].distance_voxels()) >= 0.5f) continue;
        ++near_zero;
        const float d = nearest(centre_m(i, j, k));
        within_1mm += d <= 0.001f;
        within_2mm += d <= 0.002f;
      }
    }
  EXPECT_GT(near_zero, 5'000);
  // A voxel centre within half a voxel (1 mm) of the surface along a line of
  // sight is at most ~1 mm from it; the nearest sample is a little further.
  EXPECT_GT(within_1mm, 0.99 * near_zero) << within_1mm << " of " << near_zero;
  EXPECT_GT(within_2mm, 0.999 * near_zero) << within_2mm << " of " << near_zero;
}

TEST_F(MergeBunny, BodyIsUnseenAndSurroundingsCarved) {
  const volume::Volume& vol = *volume_;
  // The middle of the bunny's body (world), well inside the surface.
  const Vec3f body{-0.02f, 0.1f, 0.0f};
  const auto o = vol.origin_m();
  const int i = int(std::lround((body.x - o[0]) / kVoxel)), j = int(std::lround((body.y - o[1]) / kVoxel)),
            k = int(std::lround((body.z - o[2]) / kVoxel));
  std::vector<Element> buf(vol.dims().x);
  vol.read_line(j, k, buf);
  EXPECT_EQ(buf[i].state, State::kUnseen);
  // Along that line, outside the body on both sides: carved.
  EXPECT_EQ(buf[2].state, State::kEmpty);
  EXPECT_EQ(buf[vol.dims().x - 3].state, State::kEmpty);
}

}  // namespace
}  // namespace holefill::merge
