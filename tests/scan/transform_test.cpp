#include <gtest/gtest.h>

#include <cmath>

#include "scan/scan.h"

namespace holefill::scan {
namespace {

void expect_near(Vec3f a, Vec3f b, float tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

// 90 degrees about +z: q = (0, 0, sin 45, cos 45).
RigidTransform quarter_turn_z() {
  const float s = std::sqrt(0.5f);
  return {{1, 2, 3}, {0, 0, s, s}};
}

TEST(ScanRigidTransform, ToWorldAppliesTheTransposedRotationThenTheTranslation) {
  // R(q) maps x to y; R^T maps x to -y.
  expect_near(quarter_turn_z().to_world({1, 0, 0}), {1, 1, 3}, 1e-6f);
  expect_near(quarter_turn_z().direction_to_world({1, 0, 0}), {0, -1, 0}, 1e-6f);
}

TEST(ScanRigidTransform, ToScanInvertsToWorld) {
  const RigidTransform x{{0.1f, -0.2f, 0.3f}, {0.2f, -0.4f, 0.1f, 0.883176f}};
  const Vec3f p{0.5f, -1.5f, 2.0f};
  expect_near(x.to_scan(x.to_world(p)), p, 1e-5f);
  expect_near(x.direction_to_scan(x.direction_to_world(p)), p, 1e-5f);
}

TEST(ScanRigidTransform, FromAxesMapsScanAxesToTheGivenWorldAxes) {
  const Vec3f ex{0, 0, -1}, ey{0, 1, 0}, ez{1, 0, 0}, origin{5, 6, 7};
  const RigidTransform x = transform_from_axes(ex, ey, ez, origin);
  expect_near(x.to_world({0, 0, 0}), origin, 1e-6f);
  expect_near(x.direction_to_world({1, 0, 0}), ex, 1e-6f);
  expect_near(x.direction_to_world({0, 1, 0}), ey, 1e-6f);
  expect_near(x.direction_to_world({0, 0, 1}), ez, 1e-6f);
  const float qn = std::sqrt(x.q[0] * x.q[0] + x.q[1] * x.q[1] + x.q[2] * x.q[2] + x.q[3] * x.q[3]);
  EXPECT_NEAR(qn, 1.0f, 1e-6f);
}

TEST(ScanRigidTransform, ComposeAppliesTheFirstThenTheSecond) {
  const RigidTransform a{{0.1f, 0.2f, 0.3f}, {0.1f, 0.7f, -0.2f, 0.677f}};
  const RigidTransform b = quarter_turn_z();
  const RigidTransform ab = compose(a, b);
  for (Vec3f p : {Vec3f{1, 0, 0}, Vec3f{0.3f, -2, 0.5f}}) expect_near(ab.to_world(p), b.to_world(a.to_world(p)), 1e-5f);
}

}  // namespace
}  // namespace holefill::scan
