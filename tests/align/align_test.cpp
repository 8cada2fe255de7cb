// Alignment on scans of known poses from the virtual scanner: perturbed poses
// come back to the truth, good poses stay put, a scan that overlaps nothing
// is left alone, stray points do not pull, and any thread count gives the
// same bits.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "align/align.h"
#include "scan/scan.h"
#include "shapes/shapes.h"

namespace holefill::align {
namespace {

constexpr double kPi = 3.14159265358979323846;
// A double torus 80 mm across, scanned at 0.4 mm with 0.02 mm of noise:
// the accuracy asked of the alignment is a fraction of a 1 mm voxel.
constexpr float kSize = 0.08f;
constexpr float kSpacing = 0.0004f;
// Where alignment leaves every point of every scan: 5 % of a 1 mm voxel,
// above the small bias that the scans' noise (sigma 0.02 mm) leaves in the
// optimum (a few hundredths of a millimetre on these scans).
constexpr double kAccuracy = 5e-5;

struct Scene {
  std::vector<scan::AlignedScan> scans;     // poses as given to align
  std::vector<scan::RigidTransform> truth;  // exact poses
  Vec3f center{};
};

const Mesh& object() {
  static const Mesh mesh = [] {
    shapes::Shape s{.kind = shapes::Kind::kDoubleTorus};
    const Vec3f extent = s.bounds_max() - s.bounds_min();
    s.scale = kSize / std::max({extent.x, extent.y, extent.z});
    return shapes::shape_mesh(s, kSize / 150);
  }();
  return mesh;
}

Scene scan_object(int views, scan::ViewLayout layout) {
  Scene scene;
  const auto simulated = scan::simulate(
      object(), {.views = views, .layout = layout, .spacing_m = kSpacing, .noise_sigma_m = 2e-5f, .seed = 7});
  for (const auto& s : simulated) {
    scan::AlignedScan a;
    a.scan = s.scan;
    a.to_world = s.true_to_world;
    a.mesh = scan::triangulate(a.scan);
    scene.scans.push_back(std::move(a));
    scene.truth.push_back(s.true_to_world);
  }
  return scene;
}

// Moves every scan but the first by exactly `translation_m` and `rotation_deg`
// about the object's centre, along random directions.
void perturb(Scene& scene, float translation_m, float rotation_deg, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> unit(0, 1);
  for (std::size_t i = 1; i < scene.scans.size(); ++i) {
    const Vec3f axis = normalized(Vec3f{unit(rng), unit(rng), unit(rng)});
    const Vec3f shift = normalized(Vec3f{unit(rng), unit(rng), unit(rng)}) * translation_m;
    const float half = static_cast<float>(rotation_deg * kPi / 360.0);
    scan::RigidTransform m;
    m.q = {axis.x * std::sin(half), axis.y * std::sin(half), axis.z * std::sin(half), std::cos(half)};
    m.t = scene.center - m.direction_to_world(scene.center) + shift;
    scene.scans[i].to_world = scan::compose(scene.scans[i].to_world, m);
  }
}

// The largest distance, over the scan's points, between where `pose` and
// the truth put them.
double pose_error(const scan::AlignedScan& s, const scan::RigidTransform& pose, const scan::RigidTransform& truth) {
  double worst = 0;
  for (const Vec3f& p : s.scan.points) worst = std::max(worst, double{norm(pose.to_world(p) - truth.to_world(p))});
  return worst;
}

double worst_error(const Scene& scene, const AlignResult& r) {
  double worst = 0;
  for (std::size_t i = 0; i < scene.scans.size(); ++i)
    worst = std::max(worst, pose_error(scene.scans[i], r.poses[i], scene.truth[i]));
  return worst;
}

TEST(Align, PerturbedPosesReturnToTheTruth) {
  Scene scene = scan_object(12, scan::ViewLayout::kFibonacci);
  perturb(scene, 0.001f, 1.0f, 3);
  double before = 0;
  for (std::size_t i = 0; i < scene.scans.size(); ++i)
    before = std::max(before, pose_error(scene.scans[i], scene.scans[i].to_world, scene.truth[i]));
  EXPECT_GT(before, 0.0015);
  const AlignResult r = align_scans(scene.scans);
  ASSERT_EQ(r.poses.size(), scene.scans.size());
  EXPECT_EQ(r.parts, 1);
  EXPECT_TRUE(r.scans[0].fixed);
  EXPECT_LT(worst_error(scene, r), kAccuracy);
  EXPECT_LT(r.after.median_m, 0.3 * r.before.median_m);
  EXPECT_LT(r.after.median_m, 3e-5);  // the noise's level (sigma 0.02 mm)
  for (std::size_t i = 1; i < scene.scans.size(); ++i) EXPECT_GT(r.scans[i].rotated_deg, 0.5);
}

TEST(Align, GoodPosesChangeNothingMeasurable) {
  const Scene scene = scan_object(12, scan::ViewLayout::kFibonacci);
  const AlignResult r = align_scans(scene.scans);
  // Within the noise's bias, and the residuals do not change.
  EXPECT_LT(worst_error(scene, r), kAccuracy);
  for (const ScanReport& s : r.scans) {
    EXPECT_LT(s.moved_m, kAccuracy);
    EXPECT_LT(s.rotated_deg, 0.05);
  }
  EXPECT_NEAR(r.after.median_m, r.before.median_m, 0.01 * r.before.median_m);
  EXPECT_NEAR(r.after.p90_m, r.before.p90_m, 0.01 * r.before.p90_m);
}

TEST(Align, AnyThreadCountGivesTheSamePoses) {
  Scene scene = scan_object(8, scan::ViewLayout::kTurntable);
  perturb(scene, 0.0005f, 0.5f, 5);
  const AlignResult one = align_scans(scene.scans, {.threads = 1});
  const AlignResult two = align_scans(scene.scans, {.threads = 2});
  const AlignResult many = align_scans(scene.scans, {.threads = 5});
  for (std::size_t i = 0; i < scene.scans.size(); ++i) {
    EXPECT_EQ(one.poses[i].t, two.poses[i].t);
    EXPECT_EQ(one.poses[i].q, two.poses[i].q);
    EXPECT_EQ(one.poses[i].t, many.poses[i].t);
    EXPECT_EQ(one.poses[i].q, many.poses[i].q);
  }
  EXPECT_EQ(one.iterations, many.iterations);
}

TEST(Align, ScanThatOverlapsNothingIsLeftAsItIsAndSaid) {
  Scene scene = scan_object(8, scan::ViewLayout::kFibonacci);
  perturb(scene, 0.001f, 1.0f, 11);
  scan::AlignedScan far = scene.scans[3];
  far.to_world.t = far.to_world.t + Vec3f{1.0f, 0, 0};
  scene.scans.push_back(far);
  scene.truth.push_back(far.to_world);
  const AlignResult r = align_scans(scene.scans);
  ASSERT_EQ(r.scans.size(), 9u);
  EXPECT_TRUE(r.scans[8].isolated);
  EXPECT_EQ(r.poses[8].t, far.to_world.t);
  EXPECT_EQ(r.poses[8].q, far.to_world.q);
  EXPECT_EQ(r.parts, 2);
  EXPECT_LT(worst_error(scene, r), kAccuracy);
}

TEST(Align, TurntableWithPartialOverlapAndStrayPointsAtSilhouettes) {
  Scene scene = scan_object(8, scan::ViewLayout::kTurntable);
  // Every point within two cells of a scan's border gets a range error of
  // up to 3 mm, as real scanners leave at silhouettes.
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<float> error(-0.003f, 0.003f);
  for (scan::AlignedScan& s : scene.scans) {
    for (int r = 0; r < s.scan.rows; ++r)
      for (int c = 0; c < s.scan.cols; ++c) {
        const std::int32_t i = s.scan.grid[static_cast<std::size_t>(r) * s.scan.cols + c];
        if (i < 0) continue;
        bool near_border = false;
        for (int dr = -2; dr <= 2; ++dr)
          for (int dc = -2; dc <= 2; ++dc) {
            const int rr = r + dr, cc = c + dc;
            near_border |= rr < 0 || cc < 0 || rr >= s.scan.rows || cc >= s.scan.cols ||
                           s.scan.grid[static_cast<std::size_t>(rr) * s.scan.cols + cc] < 0;
          }
        if (near_border) s.scan.points[static_cast<std::size_t>(i)].z += error(rng);
      }
    s.mesh = scan::triangulate(s.scan);
  }
  perturb(scene, 0.001f, 1.0f, 13);
  const AlignResult r = align_scans(scene.scans);
  EXPECT_EQ(r.parts, 1);
  EXPECT_LT(worst_error(scene, r), kAccuracy);
}

TEST(Align, MeasureReportsWithoutMoving) {
  Scene scene = scan_object(6, scan::ViewLayout::kFibonacci);
  perturb(scene, 0.001f, 1.0f, 17);
  std::vector<scan::RigidTransform> poses;
  for (const auto& s : scene.scans) poses.push_back(s.to_world);
  const AlignResult misaligned = measure_alignment(scene.scans, poses);
  const AlignResult exact = measure_alignment(scene.scans, scene.truth);
  EXPECT_EQ(misaligned.poses[2].t, poses[2].t);
  EXPECT_GT(misaligned.before.median_m, 5 * exact.before.median_m);
  ASSERT_FALSE(exact.pairs.empty());
  for (const PairReport& p : exact.pairs) {
    EXPECT_LT(p.a, p.b);
    EXPECT_GE(p.overlap, 0.0);
    EXPECT_LE(p.overlap, 1.0);
  }
}

TEST(Align, OptionsOutOfRangeAreRefused) {
  const Scene scene = scan_object(4, scan::ViewLayout::kFibonacci);
  EXPECT_THROW(align_scans(scene.scans, {.fixed_scan = 4}), InputError);
  EXPECT_THROW(align_scans(scene.scans, {.initial_distance_m = 0.001, .final_distance_m = 0.002}), InputError);
  EXPECT_THROW(align_scans(scene.scans, {.sample_spacing_m = -1}), InputError);
  EXPECT_THROW(align_scans(scene.scans, {.target_samples = 10}), InputError);
  EXPECT_THROW(align_scans({}, {}), InputError);
  std::vector<scan::RigidTransform> too_few(2);
  EXPECT_THROW(measure_alignment(scene.scans, too_few), InputError);
}

}  // namespace
}  // namespace holefill::align
