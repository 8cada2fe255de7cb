// merge_scans on hand-made scans with a known answer: a plane and a sphere
// seen from +z (and from -z through a transform).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "merge/merge.h"
#include "merge/synthetic_scans.h"

namespace holefill::merge {
namespace {

using testing::height_field_scan;
using testing::hemisphere_scan;
using testing::plane_scan;
using volume::Element;
using volume::State;
using volume::Volume;

constexpr float kVoxel = 0.001f;
constexpr float kPlaneZ = 0.0103f;  // off the voxel centres on purpose
constexpr float kPlaneHalf = 0.01f;
constexpr float kSphereR = 0.02f;
constexpr float kDistanceQuantum = 1.0f / volume::kDistanceUnitsPerVoxel;

std::vector<Element> line(const Volume& vol, int j, int k) {
  std::vector<Element> out(vol.dims().x);
  vol.read_line(j, k, out);
  return out;
}

Vec3f centre_m(const Volume& vol, int i, int j, int k) {
  const auto o = vol.origin_m();
  const double v = vol.voxel_size_m();
  return {float(o[0] + v * i), float(o[1] + v * j), float(o[2] + v * k)};
}

// Calls f(i, j, k, element, centre) for every voxel.
template <class F>
void for_each_voxel(const Volume& vol, F&& f) {
  const Dims d = vol.dims();
  std::vector<Element> buf(d.x);
  for (int k = 0; k < d.z; ++k)
    for (int j = 0; j < d.y; ++j) {
      vol.read_line(j, k, buf);
      for (int i = 0; i < d.x; ++i) f(i, j, k, buf[i], centre_m(vol, i, j, k));
    }
}

Volume merge_plane(const MergeOptions& base = {}) {
  const std::vector<scan::AlignedScan> scans = {plane_scan(kPlaneZ, kPlaneHalf, 0.0005f)};
  MergeOptions opts = base;
  opts.voxel_size_m = kVoxel;
  opts.bounds_m = std::array<Vec3f, 2>{Vec3f{-0.012f, -0.012f, -0.002f}, Vec3f{0.012f, 0.012f, 0.022f}};
  return merge_scans(scans, opts);
}

// The sphere of radius kSphereR about the world origin, its front
// hemisphere scanned from +z and, if `both`, its back one from -z.
std::vector<scan::AlignedScan> sphere_scans(bool both) {
  std::vector<scan::AlignedScan> scans = {hemisphere_scan(kSphereR, 0.0005f)};
  // Half a turn about x: scan (x, y, z) lands at world (x, -y, -z).
  if (both) scans.push_back(hemisphere_scan(kSphereR, 0.0005f, {{0, 0, 0}, {1, 0, 0, 0}}));
  return scans;
}

Element element_near(const Volume& vol, Vec3f p_m, Vec3f* centre = nullptr) {
  const auto o = vol.origin_m();
  const double v = vol.voxel_size_m();
  const int i = int(std::lround((p_m.x - o[0]) / v)), j = int(std::lround((p_m.y - o[1]) / v)),
            k = int(std::lround((p_m.z - o[2]) / v));
  if (centre) *centre = centre_m(vol, i, j, k);
  return line(vol, j, k)[i];
}

TEST(MergePlane, SeenBandHoldsSignedDistanceWeightAndNormal) {
  const MergeOptions opts{.ramp_voxels = 3.0f};
  const Volume vol = merge_plane(opts);
  int seen = 0;
  for_each_voxel(vol, [&](int, int, int, const Element& e, Vec3f p) {
    if (std::fabs(p.x) > 0.009f || std::fabs(p.y) > 0.009f) return;
    const float d = (p.z - kPlaneZ) / kVoxel;
    if (std::fabs(d) >= opts.ramp_voxels - 0.01f) return;
    ASSERT_EQ(e.state, State::kSeen) << "at z " << p.z;
    EXPECT_NEAR(e.distance_voxels(), d, 2 * kDistanceQuantum);
    // Full weight except over the back half of the ramp, where it tapers.
    const float w = d >= -1.5f ? 1.0f : (d + 3.0f) / 1.5f;
    EXPECT_NEAR(e.weight(), w, 1.0f / volume::kWeightUnitsPerOne);
    EXPECT_NEAR(e.normal().z, 1.0f, 0.01f);
    ++seen;
  });
  EXPECT_GT(seen, 17 * 17 * 6);
}

TEST(MergePlane, CarvesInFrontBeyondRampAndLeavesBehindUnseen) {
  const Volume vol = merge_plane();
  int empty = 0, unseen = 0;
  for_each_voxel(vol, [&](int, int, int, const Element& e, Vec3f p) {
    if (std::fabs(p.x) > 0.009f || std::fabs(p.y) > 0.009f) return;
    const float d = (p.z - kPlaneZ) / kVoxel;
    if (d > 3.01f) {
      EXPECT_EQ(e.state, State::kEmpty) << "in front at z " << p.z;
      ++empty;
    } else if (d < -3.01f) {
      EXPECT_EQ(e.state, State::kUnseen) << "behind at z " << p.z;
      ++unseen;
    }
  });
  EXPECT_GT(empty, 0);
  EXPECT_GT(unseen, 0);
}

TEST(MergePlane, WithoutCarvingTheFrontStaysUnseen) {
  const Volume vol = merge_plane({.carve = false});
  const volume::VolumeStats stats = volume::volume_stats(vol);
  EXPECT_EQ(stats.empty, 0);
  EXPECT_EQ(stats.seen, volume::volume_stats(merge_plane()).seen);
}

TEST(MergePlane, VoxelsOutsideTheScanFootprintAreUntouched) {
  const Volume vol = merge_plane();
  for_each_voxel(vol, [&](int, int, int, const Element& e, Vec3f p) {
    if (std::fabs(p.x) > 0.0106f || std::fabs(p.y) > 0.0106f) {
      EXPECT_EQ(e.state, State::kUnseen);
    }
  });
}

TEST(MergePlane, TwoScansWeightsAdd) {
  MergeOptions opts{.voxel_size_m = kVoxel};
  opts.bounds_m = std::array<Vec3f, 2>{Vec3f{-0.012f, -0.012f, -0.002f}, Vec3f{0.012f, 0.012f, 0.022f}};
  const std::vector<scan::AlignedScan> one = {plane_scan(kPlaneZ, kPlaneHalf, 0.0005f)};
  const std::vector<scan::AlignedScan> two = {one[0], one[0]};
  const Volume v1 = merge_scans(one, opts), v2 = merge_scans(two, opts);
  int seen = 0;
  for (int k = 0; k < v1.dims().z; ++k)
    for (int j = 0; j < v1.dims().y; ++j) {
      const auto a = line(v1, j, k), b = line(v2, j, k);
      for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a[i].state, b[i].state);
        if (a[i].state != State::kSeen) continue;
        ++seen;
        EXPECT_EQ(a[i].distance_q, b[i].distance_q);
        EXPECT_NEAR(b[i].weight_q, 2 * a[i].weight_q, 1);
      }
    }
  EXPECT_GT(seen, 0);
}

TEST(MergeSphere, FrontScanDistancesMatchLineOfSightAndTrueDistance) {
  const std::vector<scan::AlignedScan> scans = sphere_scans(false);
  const Volume vol = merge_scans(scans, {.voxel_size_m = kVoxel, .ramp_voxels = 3.0f});
  int seen_checked = 0, pole_checked = 0;
  for_each_voxel(vol, [&](int, int, int, const Element& e, Vec3f p) {
    const float rho2 = p.x * p.x + p.y * p.y;
    if (rho2 > 0.64f * kSphereR * kSphereR) return;
    const float d_los = (p.z - std::sqrt(kSphereR * kSphereR - rho2)) / kVoxel;
    if (std::fabs(d_los) >= 2.95f) return;
    ASSERT_EQ(e.state, State::kSeen) << p.x << " " << p.y << " " << p.z;
    EXPECT_NEAR(e.distance_voxels(), d_los, 0.05f);
    EXPECT_GT(dot(e.normal(), normalized(p)), 0.98f);
    ++seen_checked;
    if (rho2 < 0.04f * kSphereR * kSphereR) {
      EXPECT_NEAR(e.distance_voxels(), (norm(p) - kSphereR) / kVoxel, 0.1f);
      ++pole_checked;
    }
  });
  EXPECT_GT(seen_checked, 3000);
  EXPECT_GT(pole_checked, 50);
}

TEST(MergeSphere, RigidlyMovedScanKeepsLineOfSightDistancesAndCarving) {
  const scan::RigidTransform pose{{0.013f, -0.021f, 0.004f}, {0.3f, -0.5f, 0.2f, 0.78f}};
  const std::vector<scan::AlignedScan> scans = {hemisphere_scan(kSphereR, 0.0005f, pose)};
  const Volume vol = merge_scans(scans, {.voxel_size_m = kVoxel, .margin_voxels = 6.0f});
  int seen_checked = 0, empty_checked = 0;
  for_each_voxel(vol, [&](int, int, int, const Element& e, Vec3f p_world) {
    const Vec3f p = pose.to_scan(p_world);
    const float rho2 = p.x * p.x + p.y * p.y;
    if (rho2 > 0.64f * kSphereR * kSphereR) return;
    const float d_los = (p.z - std::sqrt(kSphereR * kSphereR - rho2)) / kVoxel;
    if (std::fabs(d_los) < 2.95f) {
      ASSERT_EQ(e.state, State::kSeen) << p.x << " " << p.y << " " << p.z;
      EXPECT_NEAR(e.distance_voxels(), d_los, 0.05f);
      EXPECT_GT(dot(e.normal(), pose.direction_to_world(normalized(p))), 0.98f);
      ++seen_checked;
    } else if (d_los > 3.05f) {
      ASSERT_EQ(e.state, State::kEmpty) << p.x << " " << p.y << " " << p.z;
      ++empty_checked;
    } else if (d_los < -3.05f) {
      ASSERT_EQ(e.state, State::kUnseen) << p.x << " " << p.y << " " << p.z;
    }
  });
  EXPECT_GT(seen_checked, 3000);
  EXPECT_GT(empty_checked, 1000);
}

TEST(MergeSphere, BothSidesCarveOutsideAndLeaveInsideUnseen) {
  const std::vector<scan::AlignedScan> scans = sphere_scans(true);
  const Volume vol = merge_scans(scans, {.voxel_size_m = kVoxel, .margin_voxels = 8.0f});
  const float outside = kSphereR + 6 * kVoxel;
  EXPECT_EQ(element_near(vol, {0, 0, 0}).state, State::kUnseen);
  EXPECT_EQ(element_near(vol, {0.005f, -0.004f, 0.003f}).state, State::kUnseen);
  EXPECT_EQ(element_near(vol, {0, 0, outside}).state, State::kEmpty);
  EXPECT_EQ(element_near(vol, {0, 0, -outside}).state, State::kEmpty);
  EXPECT_EQ(element_near(vol, {0.004f, 0.002f, -outside}).state, State::kEmpty);
  // Beside the sphere: off both images, or on pixels without surface.
  EXPECT_EQ(element_near(vol, {outside, 0, 0}).state, State::kUnseen);
  EXPECT_EQ(element_near(vol, {0.9f * kSphereR, 0.9f * kSphereR, 0}).state, State::kUnseen);
  // Just outside each pole: SEEN, positive (in front of its scanner).
  for (float side : {1.0f, -1.0f}) {
    Vec3f c;
    const Element e = element_near(vol, {0, 0, side * (kSphereR + kVoxel)}, &c);
    ASSERT_EQ(e.state, State::kSeen);
    EXPECT_NEAR(e.distance_voxels(), (std::fabs(c.z) - kSphereR) / kVoxel, 0.05f);
    EXPECT_GT(e.distance_voxels(), 0.5f);
    EXPECT_NEAR(e.normal().z, side, 0.02f);
  }
}

TEST(MergeSphere, SameResultForOneAndTwoThreads) {
  const std::vector<scan::AlignedScan> scans = sphere_scans(true);
  const Volume a = merge_scans(scans, {.voxel_size_m = 0.0007, .threads = 1});
  const Volume b = merge_scans(scans, {.voxel_size_m = 0.0007, .threads = 2});
  ASSERT_EQ(a.dims(), b.dims());
  for (int k = 0; k < a.dims().z; ++k)
    for (int j = 0; j < a.dims().y; ++j) ASSERT_EQ(line(a, j, k), line(b, j, k)) << "line " << j << ", " << k;
  EXPECT_GT(volume::volume_stats(a).seen, 0);
}

// A wall 3 voxels thick seen from both sides, with ramps of 6 voxels: each
// side's back ramp reaches through the wall into the free space in front of
// the other side.
struct ThinWall {
  static constexpr float kHalfThickness = 0.0015f;  // metres; voxel centres at k mm, so faces between them
  static Volume merge(float deep_back_voxels) {
    // The bottom face: a plane at +half in the scan frame, turned half a turn
    // about x, so it lands at -half facing -z.
    const std::vector<scan::AlignedScan> scans = {
        plane_scan(kHalfThickness, kPlaneHalf, 0.0005f),
        height_field_scan([](float, float) { return std::optional<float>(kHalfThickness); }, -kPlaneHalf, -kPlaneHalf,
                          0.0005f, 41, 41, {{0, 0, 0}, {1, 0, 0, 0}})};
    MergeOptions opts{.voxel_size_m = kVoxel, .ramp_voxels = 6.0f, .deep_back_voxels = deep_back_voxels};
    opts.bounds_m = std::array<Vec3f, 2>{Vec3f{-0.012f, -0.012f, -0.012f}, Vec3f{0.012f, 0.012f, 0.012f}};
    return merge_scans(scans, opts);
  }
  // Voxels near the wall's middle whose sign is not their true side (inside
  // the wall negative, outside positive), of those SEEN within `band` voxels
  // of a face.
  static int wrong_sides(const Volume& vol, float band, int* checked) {
    int wrong = 0;
    for_each_voxel(vol, [&](int, int, int, const Element& e, Vec3f p) {
      if (std::fabs(p.x) > 0.008f || std::fabs(p.y) > 0.008f || e.state != State::kSeen) return;
      const float outside = (std::fabs(p.z) - kHalfThickness) / kVoxel;  // > 0 outside the wall
      if (std::fabs(outside) > band) return;
      ++*checked;
      if ((e.distance_voxels() > 0) != (outside > 0)) ++wrong;
    });
    return wrong;
  }
};

TEST(MergeDeepBack, AWallThinnerThanTheRampKeepsBothFacesWhereTheyWere) {
  int checked = 0;
  const Volume vol = ThinWall::merge(1.5f);
  EXPECT_EQ(ThinWall::wrong_sides(vol, 3.0f, &checked), 0);
  EXPECT_GT(checked, 17 * 17 * 4);
  // Just outside each face: the distance its own scan measured.
  for (float side : {1.0f, -1.0f}) {
    Vec3f c;
    const Element e = element_near(vol, {0, 0, side * 0.002f}, &c);
    ASSERT_EQ(e.state, State::kSeen);
    EXPECT_NEAR(e.distance_voxels(), (std::fabs(c.z) - ThinWall::kHalfThickness) / kVoxel, 0.05f);
  }
}

TEST(MergeDeepBack, WithoutItTheBackRampsPullTheFacesOutward) {
  // VRIP's average: the other side's back ramp outweighs the thin free
  // space in front of each face, so voxels outside the wall read inside.
  int checked = 0;
  EXPECT_GT(ThinWall::wrong_sides(ThinWall::merge(0.0f), 3.0f, &checked), 17 * 17);
}

TEST(MergeDeepBack, AThickPartIsUnchanged) {
  // The sphere's two sides are 40 voxels apart: no voxel is in front of one
  // scan's surface and deep behind the other's, so nothing is dropped.
  const std::vector<scan::AlignedScan> scans = sphere_scans(true);
  const Volume a = merge_scans(scans, {.voxel_size_m = kVoxel, .margin_voxels = 8.0f});
  const Volume b = merge_scans(scans, {.voxel_size_m = kVoxel, .deep_back_voxels = 1.5f, .margin_voxels = 8.0f});
  ASSERT_EQ(a.dims(), b.dims());
  for (int k = 0; k < a.dims().z; ++k)
    for (int j = 0; j < a.dims().y; ++j) ASSERT_EQ(line(a, j, k), line(b, j, k)) << "line " << j << ", " << k;
}

// Skipping the runs far from every surface must change nothing: the
// sphere seen from random directions at random voxel sizes, with and
// without carving and its margin, merged both ways, voxel for voxel, the
// weak evidence included.
TEST(MergeSkipFarRuns, SameVolumeAsVoxelByVoxelFromRandomViews) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::uniform_real_distribution<double> voxel(0.0004, 0.0012);
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<scan::AlignedScan> scans;
    for (int s = 0; s < 3; ++s) {
      std::array<float, 4> q{unit(rng), unit(rng), unit(rng), unit(rng)};
      const float n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      for (float& c : q) c /= n;
      scans.push_back(hemisphere_scan(kSphereR, 0.0005f, {{0.002f * unit(rng), 0.002f * unit(rng), 0}, q}));
    }
    MergeOptions opts{.voxel_size_m = voxel(rng), .carve = trial % 3 != 2, .carve_margin_voxels = float(trial % 2)};
    const MergeResult fast = merge_scans_with_evidence(scans, opts);
    opts.skip_far_runs = false;
    const MergeResult reference = merge_scans_with_evidence(scans, opts);
    for (const auto& [a, b] :
         {std::pair{&fast.volume, &reference.volume}, std::pair{&fast.weak_evidence, &reference.weak_evidence}}) {
      ASSERT_EQ(a->dims(), b->dims());
      for (int k = 0; k < a->dims().z; ++k)
        for (int j = 0; j < a->dims().y; ++j)
          ASSERT_EQ(line(*a, j, k), line(*b, j, k)) << "trial " << trial << ", line " << j << ", " << k;
    }
    const volume::VolumeStats stats = volume::volume_stats(fast.volume);
    EXPECT_GT(stats.seen, 0);
    if (opts.carve) {
      EXPECT_GT(stats.empty, stats.seen);
    }
  }
}

// Every voxel of two merges, and of their weak evidence, the same.
void expect_same_merge(const MergeResult& a, const MergeResult& b, const std::string& what) {
  for (const auto& [x, y] : {std::pair{&a.volume, &b.volume}, std::pair{&a.weak_evidence, &b.weak_evidence}}) {
    ASSERT_EQ(x->dims(), y->dims()) << what;
    for (int k = 0; k < x->dims().z; ++k)
      for (int j = 0; j < x->dims().y; ++j)
        ASSERT_EQ(line(*x, j, k), line(*y, j, k)) << what << ", line " << j << ", " << k;
  }
}

// A bumpy height field with random holes (cells with no point, so that
// the depth image has gaps and ragged silhouettes), `lift` metres up the
// scanner's axis in its own frame, seen through `to_world`.
scan::AlignedScan bumpy_scan(std::mt19937& rng, float lift, scan::RigidTransform to_world) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const float a = 0.002f + 0.004f * unit(rng), fx = 200.0f + 300.0f * unit(rng), fy = 200.0f + 300.0f * unit(rng);
  const float hole_x = 0.02f * (unit(rng) - 0.5f), hole_y = 0.02f * (unit(rng) - 0.5f), hole_r = 0.004f * unit(rng);
  const float drop = 0.2f * unit(rng);  // share of single points missing
  const std::uint32_t seed = static_cast<std::uint32_t>(rng());
  return testing::height_field_scan(
      [=](float x, float y) -> std::optional<float> {
        if (x * x + y * y > 0.015f * 0.015f) return std::nullopt;
        if ((x - hole_x) * (x - hole_x) + (y - hole_y) * (y - hole_y) < hole_r * hole_r) return std::nullopt;
        // A point drops by a hash of its grid cell, so the normals' central
        // differences (a quarter cell off) see the same surface.
        const auto c = static_cast<std::uint32_t>(std::lround((x + 0.016f) / 0.0005f));
        const auto r = static_cast<std::uint32_t>(std::lround((y + 0.016f) / 0.0005f));
        std::uint32_t h = (c * 73856093u) ^ (r * 19349663u) ^ seed;
        h ^= h >> 13;
        h *= 0x5bd1e995u;
        h ^= h >> 15;
        if (static_cast<float>(h & 0xffffu) / 65536.0f < drop) return std::nullopt;
        return lift + a * std::sin(fx * x) * std::cos(fy * y);
      },
      -0.016f, -0.016f, 0.0005f, 65, 65, to_world);
}

scan::RigidTransform random_pose(std::mt19937& rng, float lift) {
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::array<float, 4> q{unit(rng), unit(rng), unit(rng), unit(rng)};
  const float n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (float& c : q) c /= n;
  // p_world = R(q)^T p + t: the lifted surface is brought back near the
  // world's origin.
  scan::RigidTransform pose{{0, 0, 0}, q};
  const Vec3f back = pose.direction_to_world(Vec3f{0, 0, lift});
  pose.t = Vec3f{0.002f * unit(rng) - back.x, 0.002f * unit(rng) - back.y, 0.002f * unit(rng) - back.z};
  return pose;
}

// The pyramid's whole-run decisions against the dense reference (every
// voxel against every scan, dense lines): bumpy scans with holes from
// random views, with every option that changes what a voxel gets (carving
// and its margin, deep back, the taper, ramp, weak distance), far from and
// near the scanner (depths of thousands of voxels, where float's steps are
// largest).
// Case `trial` of the bumpy scans: `count` of them from random views, near
// the scanner (even trials) or far from it (depths of thousands of voxels),
// with random values of every option that changes what a voxel gets.
struct BumpyCase {
  std::vector<scan::AlignedScan> scans;
  MergeOptions opts;
};
BumpyCase bumpy_case(std::mt19937& rng, int trial, int count) {
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::uniform_real_distribution<double> voxel(0.0003, 0.001);
  const float lift = trial % 2 ? 1.5f : 0.0f;
  BumpyCase c;
  for (int s = 0; s < count; ++s) c.scans.push_back(bumpy_scan(rng, lift, random_pose(rng, lift)));
  c.opts = {.voxel_size_m = voxel(rng),
            .ramp_voxels = 1.0f + 7.0f * unit(rng),
            .taper_back = trial % 4 != 3,
            .deep_back_voxels = trial % 3 == 0 ? 0.0f : 3.0f * unit(rng),
            .carve = trial != 5,
            .carve_margin_voxels = float(trial % 3),
            .margin_voxels = 24.0f,
            .weak_carve_voxels = 4.0f * unit(rng)};
  return c;
}

TEST(MergeSkipFarRuns, SameAsDenseReferenceOnBumpyScansWithHoles) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 8; ++trial) {
    auto [scans, opts] = bumpy_case(rng, trial, 4);
    const MergeResult fast = merge_scans_with_evidence(scans, opts);
    opts.skip_far_runs = false;
    const MergeResult reference = merge_scans_with_evidence(scans, opts);
    expect_same_merge(fast, reference, "trial " + std::to_string(trial));
    const volume::VolumeStats stats = volume::volume_stats(fast.volume);
    EXPECT_GT(stats.seen, 1000) << "trial " << trial;
    EXPECT_EQ(stats.empty > 1000, opts.carve) << "trial " << trial;
    EXPECT_GT(volume::volume_stats(fast.weak_evidence).unseen, 0) << "trial " << trial;
  }
}

// The voxel loop sorting 8 voxels at a time (AVX2, where the processor has
// it) against one voxel at a time: the same bumpy scans from random views,
// near and far from the scanner, with the options that change what a
// voxel gets, both with the pyramid's shortcuts and without (where the
// loop sees every voxel).
TEST(MergeVoxelLoop, SortingEightVoxelsAtATimeChangesNoVoxel) {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 6; ++trial) {
    auto [scans, opts] = bumpy_case(rng, trial, 3);
    opts.skip_far_runs = trial % 4 < 2;
    const MergeResult vector = merge_scans_with_evidence(scans, opts);
    detail::use_vector_voxel_loop(false);
    const MergeResult scalar = merge_scans_with_evidence(scans, opts);
    detail::use_vector_voxel_loop(true);
    expect_same_merge(vector, scalar, "trial " + std::to_string(trial));
    EXPECT_GT(volume::volume_stats(vector.volume).seen, 1000) << "trial " << trial;
  }
}

// images_rendered comes once, and once it has, the merge reads the scans no
// more: freeing them there changes no voxel.
TEST(MergeImagesRendered, TheScansFreedWhenTheImagesAreRenderedChangeNothing) {
  std::mt19937 rng(41);
  std::vector<scan::AlignedScan> scans;
  for (int s = 0; s < 3; ++s) scans.push_back(bumpy_scan(rng, 0.0f, random_pose(rng, 0.0f)));
  MergeOptions opts{.voxel_size_m = 0.0005, .margin_voxels = 8.0f};
  const MergeResult kept = merge_scans_with_evidence(scans, opts);
  int calls = 0;
  opts.images_rendered = [&] {
    ++calls;
    for (scan::AlignedScan& s : scans) s = {};
  };
  const MergeResult freed = merge_scans_with_evidence(scans, opts);
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(scans.front().mesh.mesh.positions.empty());
  expect_same_merge(freed, kept, "scans freed");
  EXPECT_GT(volume::volume_stats(freed.volume).seen, 1000);
}

// A campaign merged in bricks: each random box of the grid, merged from
// only the scans that reach it, holds exactly that box of the whole merge,
// its weak evidence included; the boxes of split_grid's kind tile the
// grid, so pasting them gives the whole merge back.
TEST(MergeRegion, EveryBoxFromTheScansThatReachItIsThatBoxOfTheWholeMerge) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (int trial = 0; trial < 4; ++trial) {
    const float lift = trial % 2 ? 1.5f : 0.0f;
    std::vector<scan::AlignedScan> scans;
    for (int s = 0; s < 5; ++s) scans.push_back(bumpy_scan(rng, lift, random_pose(rng, lift)));
    MergeOptions opts{.voxel_size_m = 0.0004 + 0.0004 * unit(rng),
                      .deep_back_voxels = trial % 2 ? 2.0f : 0.0f,
                      .carve = trial != 3,
                      .carve_margin_voxels = float(trial % 3),
                      .margin_voxels = 24.0f};
    const MergeResult whole = merge_scans_with_evidence(scans, opts);
    const MergeGrid grid = merge_grid(scans, opts);
    ASSERT_EQ(grid.dims, whole.volume.dims());
    opts.grid = grid;
    Volume pasted(grid.dims, opts.voxel_size_m, grid.origin_m, Element::empty());
    Volume pasted_weak(grid.dims, opts.voxel_size_m, grid.origin_m, Element::unseen());
    // Cuts at random voxels (not on the merge's 8-voxel tiles), three per axis.
    auto cuts = [&](int n) {
      std::vector<int> at{0, n};
      for (int c = 0; c < 2; ++c) at.push_back(1 + static_cast<int>(unit(rng) * float(n - 2)));
      std::sort(at.begin(), at.end());
      return at;
    };
    const std::vector<int> cx = cuts(grid.dims.x), cy = cuts(grid.dims.y), cz = cuts(grid.dims.z);
    std::size_t dropped = 0;
    for (std::size_t i = 0; i + 1 < cx.size(); ++i)
      for (std::size_t j = 0; j + 1 < cy.size(); ++j)
        for (std::size_t k = 0; k + 1 < cz.size(); ++k) {
          const Box box{cx[i], cx[i + 1] - 1, cy[j], cy[j + 1] - 1, cz[k], cz[k + 1] - 1};
          if (box.is_empty()) continue;
          std::vector<scan::AlignedScan> reaching;
          for (std::size_t s : scans_reaching(scans, opts, box)) reaching.push_back(scans[s]);
          dropped += scans.size() - reaching.size();
          MergeOptions part_opts = opts;
          part_opts.region = box;
          const MergeResult part = merge_scans_with_evidence(reaching, part_opts);
          ASSERT_EQ(part.volume.dims(), (Dims{box.x1 - box.x0 + 1, box.y1 - box.y0 + 1, box.z1 - box.z0 + 1}));
          const std::array<int, 3> first{box.x0, box.y0, box.z0};
          for (int a = 0; a < 3; ++a)
            EXPECT_NEAR(part.volume.origin_m()[a], grid.origin_m[a] + opts.voxel_size_m * first[a], 1e-12);
          volume::paste(pasted, part.volume, {box.x0, box.y0, box.z0});
          volume::paste(pasted_weak, part.weak_evidence, {box.x0, box.y0, box.z0});
        }
    expect_same_merge({std::move(pasted), std::move(pasted_weak)}, whole, "trial " + std::to_string(trial));
    EXPECT_GT(dropped, 0u) << "trial " << trial << ": every box read every scan";
  }
}

TEST(MergeRegion, ABoxOutsideTheGridIsRefusedNamingTheRegion) {
  const std::vector<scan::AlignedScan> scans = {plane_scan(0.005f, 0.01f, 0.0005f)};
  MergeOptions opts{.voxel_size_m = 0.001};
  const Dims d = merge_grid(scans, opts).dims;
  opts.region = Box{0, d.x, 0, 0, 0, 0};
  try {
    merge_scans(scans, opts);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("region"), std::string::npos) << e.what();
  }
}

TEST(MergeGrid, DefaultGridIsTheScanBoxGrownByTheMargin) {
  const std::vector<scan::AlignedScan> scans = {plane_scan(0.005f, 0.01f, 0.0005f)};
  const Volume vol = merge_scans(scans, {.voxel_size_m = 0.001, .margin_voxels = 4.0f});
  EXPECT_EQ(vol.dims(), (Dims{29, 29, 9}));
  EXPECT_NEAR(vol.origin_m()[0], -0.014, 1e-7);
  EXPECT_NEAR(vol.origin_m()[2], 0.001, 1e-7);
  EXPECT_DOUBLE_EQ(vol.voxel_size_m(), 0.001);
}

TEST(MergeProgress, ReportsMergeFromZeroToOne) {
  std::vector<double> fractions;
  const std::vector<scan::AlignedScan> scans = {plane_scan(0.005f, 0.01f, 0.0005f)};
  merge_scans(scans, {.voxel_size_m = 0.001, .progress = [&](std::string_view stage, double f) {
                        EXPECT_EQ(stage, "merge");
                        fractions.push_back(f);
                      }});
  ASSERT_GE(fractions.size(), 2u);
  EXPECT_EQ(fractions.front(), 0.0);
  EXPECT_EQ(fractions.back(), 1.0);
  for (std::size_t i = 1; i < fractions.size(); ++i) EXPECT_GE(fractions[i], fractions[i - 1]);
}

void expect_input_error(const MergeOptions& opts, const std::string& field) {
  const std::vector<scan::AlignedScan> scans = {plane_scan(0.005f, 0.01f, 0.0005f)};
  try {
    merge_scans(scans, opts);
    ADD_FAILURE() << "no InputError for " << field;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(MergeOptionsCheck, VoxelSizeNotPositiveThrowsNamingField) {
  expect_input_error({.voxel_size_m = 0}, "voxel_size_m");
  expect_input_error({.voxel_size_m = -0.001}, "voxel_size_m");
  expect_input_error({.voxel_size_m = std::nan("")}, "voxel_size_m");
}

TEST(MergeOptionsCheck, RampOutsideOneToSixteenThrowsNamingField) {
  expect_input_error({.ramp_voxels = 0.5f}, "ramp_voxels");
  expect_input_error({.ramp_voxels = 17.0f}, "ramp_voxels");
}

TEST(MergeOptionsCheck, NegativeMarginOrThreadsThrowNamingField) {
  expect_input_error({.margin_voxels = -1.0f}, "margin_voxels");
  expect_input_error({.threads = -2}, "threads");
}

TEST(MergeOptionsCheck, InvertedBoundsThrowNamingField) {
  MergeOptions opts;
  opts.bounds_m = std::array<Vec3f, 2>{Vec3f{0, 0, 0}, Vec3f{1, -1, 1}};
  expect_input_error(opts, "bounds_m");
}

TEST(MergeOptionsCheck, GridTooLargeThrows) { expect_input_error({.voxel_size_m = 1e-9}, "voxel_size_m"); }

TEST(MergeScanCheck, MismatchedNormalsThrowNamingScan) {
  std::vector<scan::AlignedScan> scans = {plane_scan(0.005f, 0.01f, 0.0005f)};
  scans[0].mesh.normals.pop_back();
  try {
    merge_scans(scans, {.voxel_size_m = 0.001});
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("synthetic.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("normals"), std::string::npos) << e.what();
  }
}

TEST(MergeScanCheck, TriangleIndexPastVerticesThrowsNamingTriangle) {
  std::vector<scan::AlignedScan> scans = {plane_scan(0.005f, 0.01f, 0.0005f)};
  scans[0].mesh.mesh.triangles[7][1] = 1u << 30;
  try {
    merge_scans(scans, {.voxel_size_m = 0.001});
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("triangle 7"), std::string::npos) << e.what();
  }
}

TEST(MergeScanCheck, NoScansAndNoBoundsThrows) { EXPECT_THROW(merge_scans({}, {.voxel_size_m = 0.001}), InputError); }

}  // namespace
}  // namespace holefill::merge

namespace holefill::merge {
namespace {

// Weak carving: carved by exactly one scan, within weak_carve_voxels beyond
// its ramp. One plane scan: the EMPTY layer right in front of the ramp is
// weak, the EMPTY farther out is not; the same scan twice carves every voxel
// twice, so nothing is weak; and the volume is the same as merge_scans's.
TEST(MergeWeakCarving, OneScanNearItsSurfaceIsWeakTwoScansAreNot) {
  MergeOptions opts{.voxel_size_m = kVoxel, .ramp_voxels = 3.0f, .weak_carve_voxels = 2.0f};
  opts.bounds_m = std::array<Vec3f, 2>{Vec3f{-0.012f, -0.012f, -0.002f}, Vec3f{0.012f, 0.012f, 0.022f}};
  const std::vector<scan::AlignedScan> one = {plane_scan(kPlaneZ, kPlaneHalf, 0.0005f)};
  const MergeResult r = merge_scans_with_evidence(one, opts);
  const Volume plain = merge_scans(one, opts);
  int weak = 0, strong = 0;
  for_each_voxel(r.volume, [&](int i, int j, int k, const Element& e, Vec3f p) {
    ASSERT_EQ(e, line(plain, j, k)[i]);
    const bool is_weak = line(r.weak_evidence, j, k)[i].state == State::kUnseen;
    if (is_weak) {
      ASSERT_EQ(e.state, State::kEmpty);
    }
    if (std::fabs(p.x) > 0.009f || std::fabs(p.y) > 0.009f || e.state != State::kEmpty) return;
    const float d = (p.z - kPlaneZ) / kVoxel;
    if (d > 3.01f && d < 4.99f) {
      EXPECT_TRUE(is_weak) << "at d " << d;
      ++weak;
    } else if (d > 5.01f) {
      EXPECT_FALSE(is_weak) << "at d " << d;
      ++strong;
    }
  });
  EXPECT_GT(weak, 17 * 17);
  EXPECT_GT(strong, 17 * 17);
  const MergeResult twice = merge_scans_with_evidence(std::vector<scan::AlignedScan>{one[0], one[0]}, opts);
  EXPECT_EQ(volume::volume_stats(twice.weak_evidence).unseen, 0);
  EXPECT_THROW(merge_scans_with_evidence(one, {.weak_carve_voxels = -1}), InputError);
  EXPECT_THROW(merge_scans_with_evidence(one, {.disagreement_ratio = 2}), InputError);
}

// Two scans of one plane, misregistered by two voxels: the voxel between
// the two surfaces is behind one and in front of the other, so its evidence
// is disputed; voxels on the same side of both are not.
TEST(MergeWeakEvidence, ScansThatDisagreeAboutTheSideAreWeak) {
  MergeOptions opts{.voxel_size_m = kVoxel, .ramp_voxels = 3.0f};
  opts.bounds_m = std::array<Vec3f, 2>{Vec3f{-0.012f, -0.012f, -0.002f}, Vec3f{0.012f, 0.012f, 0.022f}};
  const std::vector<scan::AlignedScan> scans = {plane_scan(kPlaneZ, kPlaneHalf, 0.0005f),
                                                plane_scan(kPlaneZ + 2 * kVoxel, kPlaneHalf, 0.0005f)};
  const MergeResult r = merge_scans_with_evidence(scans, opts);
  auto weak_at = [&](float z) {
    Vec3f centre;
    const Element e = element_near(r.volume, {0.001f, 0.001f, z}, &centre);
    EXPECT_EQ(e.state, State::kSeen) << "at z " << z;
    return element_near(r.weak_evidence, {0.001f, 0.001f, z}).state == State::kUnseen;
  };
  EXPECT_TRUE(weak_at(kPlaneZ + kVoxel));          // d = +1 and -1
  EXPECT_FALSE(weak_at(kPlaneZ + 4.5f * kVoxel));  // in front of both
  EXPECT_FALSE(weak_at(kPlaneZ - 0.5f * kVoxel));  // behind both
}

}  // namespace
}  // namespace holefill::merge

namespace holefill::merge {
namespace {

TEST(MergeEstimate, GridIsExactAndSeenIsWithinAFactorOfTheMerge) {
  const std::vector<scan::AlignedScan> scans = sphere_scans(true);
  for (double voxel : {0.0005, 0.001, 0.002}) {
    const MergeOptions opts{.voxel_size_m = voxel, .ramp_voxels = 3.0f};
    const MergeEstimate e = estimate_merge_memory(scans, opts);
    const Volume vol = merge_scans(scans, opts);
    EXPECT_EQ(e.dims, vol.dims());
    EXPECT_EQ(e.index_bytes, static_cast<std::uint64_t>(vol.dims().y) * vol.dims().z * sizeof(volume::EncodedLine));
    EXPECT_GT(e.image_bytes, 0u);
    const auto seen = static_cast<double>(volume::volume_stats(vol).seen);
    EXPECT_GT(static_cast<double>(e.seen_voxels), 0.7 * seen) << "voxel " << voxel;
    EXPECT_LT(static_cast<double>(e.seen_voxels), 2.0 * seen) << "voxel " << voxel;
    EXPECT_EQ(e.bytes, e.image_bytes + e.index_bytes + 8 * e.seen_voxels);
  }
}

TEST(MergeEstimate, AMergeOverItsLimitIsRefusedBeforeItStarts) {
  const std::vector<scan::AlignedScan> scans = sphere_scans(true);
  MergeOptions opts{.voxel_size_m = 0.001};
  const std::uint64_t bytes = estimate_merge_memory(scans, opts).bytes;
  opts.max_memory_bytes = bytes - 1;
  try {
    (void)merge_scans(scans, opts);
    ADD_FAILURE() << "over the limit";
  } catch (const ResourceError& e) {
    EXPECT_NE(std::string(e.what()).find("merge needs about"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("max_memory_bytes"), std::string::npos) << e.what();
  }
  opts.max_memory_bytes = bytes;
  EXPECT_NO_THROW((void)merge_scans(scans, opts));
}

}  // namespace
}  // namespace holefill::merge
