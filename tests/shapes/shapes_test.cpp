#include <gtest/gtest.h>

// See tests/mesh/marching_cubes_test.cpp: designated initializers of options.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

#include <cmath>
#include <random>

#include "mesh/mesh.h"
#include "shapes/closed_manifold_check.h"
#include "shapes/shapes.h"

namespace holefill::shapes {
namespace {

using test::check_closed_manifold;

constexpr Kind kAllKinds[] = {Kind::kSphere,       Kind::kTorus,    Kind::kDoubleTorus, Kind::kTripleTorus,
                              Kind::kPocketSphere, Kind::kCylinder, Kind::kBox,         Kind::kStatue};
// The shapes without creases: their gradient is continuous near the surface.
constexpr Kind kSmoothKinds[] = {Kind::kSphere, Kind::kTorus, Kind::kDoubleTorus, Kind::kTripleTorus,
                                 Kind::kPocketSphere};
// The shapes with flat faces and sharp edges, that stand on a turntable.
constexpr Kind kCreasedKinds[] = {Kind::kCylinder, Kind::kBox, Kind::kStatue};

// Contours the shape on a grid fitted to it and then shifted by `shift`
// voxels, so the surface meets the grid at other places.
Mesh mesh_on_shifted_grid(const Shape& shape, float voxel, Vec3f shift) {
  GridFit fit = fit_grid(shape, voxel, 3);
  fit.origin += shift * voxel;
  const std::vector<float> values = sample(shape, fit.dims, fit.origin, voxel);
  return mesh::marching_cubes(mesh::DenseSampler(values, fit.dims),
                              {.origin = fit.origin, .voxel_size = voxel, .threads = 1});
}

TEST(Shapes, NamesRoundTrip) {
  for (const Kind k : kAllKinds) EXPECT_EQ(parse_kind(name(k)), k);
  EXPECT_EQ(parse_kind("double-torus"), Kind::kDoubleTorus);
  EXPECT_EQ(parse_kind("cylinder"), Kind::kCylinder);
  EXPECT_EQ(parse_kind("box"), Kind::kBox);
  EXPECT_EQ(parse_kind("statue"), Kind::kStatue);
}

TEST(Shapes, UnknownNameThrowsInputErrorNamingIt) {
  try {
    parse_kind("klein-bottle");
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("klein-bottle"), std::string::npos) << e.what();
  }
}

TEST(Shapes, GenusIsDeclared) {
  EXPECT_EQ((Shape{.kind = Kind::kSphere}).genus(), 0);
  EXPECT_EQ((Shape{.kind = Kind::kTorus}).genus(), 1);
  EXPECT_EQ((Shape{.kind = Kind::kDoubleTorus}).genus(), 2);
  EXPECT_EQ((Shape{.kind = Kind::kTripleTorus}).genus(), 3);
  EXPECT_EQ((Shape{.kind = Kind::kPocketSphere}).genus(), 0);
  EXPECT_EQ((Shape{.kind = Kind::kCylinder}).genus(), 0);
  EXPECT_EQ((Shape{.kind = Kind::kBox}).genus(), 0);
  EXPECT_EQ((Shape{.kind = Kind::kStatue}).genus(), 0);
}

TEST(Shapes, MeshHasTheShapesGenusAtSeveralResolutionsAndOffsets) {
  const Vec3f shifts[] = {{0, 0, 0}, {0.5f, 0.25f, 0.125f}, {0.37f, 0.81f, 0.59f}};
  for (const Kind k : kAllKinds) {
    const Shape shape{.kind = k, .center = {0.3f, -1.2f, 2.0f}, .scale = 1.5f};
    for (const float voxel : {0.12f, 0.08f, 0.05f}) {
      for (const Vec3f shift : shifts) {
        SCOPED_TRACE(std::string(name(k)) + " voxel " + std::to_string(voxel) + " shift " + std::to_string(shift.x));
        const auto check = check_closed_manifold(mesh_on_shifted_grid(shape, voxel, shift));
        ASSERT_TRUE(check.is_closed_manifold) << check.problem;
        EXPECT_EQ(check.components, 1u);
        EXPECT_EQ(check.genus, shape.genus());
      }
    }
  }
}

TEST(Shapes, ShapeMeshIsClosedWithTheShapesGenus) {
  for (const Kind k : kAllKinds) {
    SCOPED_TRACE(name(k));
    const Shape shape{.kind = k, .center = {1, 2, 3}, .scale = 0.02f};  // 2 cm shapes
    const auto check = check_closed_manifold(shape_mesh(shape, 0.001f));
    ASSERT_TRUE(check.is_closed_manifold) << check.problem;
    EXPECT_EQ(check.components, 1u);
    EXPECT_EQ(check.genus, shape.genus());
    EXPECT_GT(check.signed_volume, 0.0);
  }
}

TEST(Shapes, MeshVerticesLieOnTheSurfaceWithinAFractionOfAVoxel) {
  for (const Kind k : kAllKinds) {
    SCOPED_TRACE(name(k));
    const Shape shape{.kind = k, .center = {-0.5f, 0.2f, 0.1f}, .scale = 2.0f};
    const float voxel = 0.1f;
    const Mesh m = shape_mesh(shape, voxel);
    ASSERT_FALSE(m.positions.empty());
    for (const Vec3f p : m.positions) ASSERT_LT(std::abs(shape.value(p)), 0.25f * voxel);
  }
}

// The shape's gradient at p by central differences of 1/1000 of its scale.
Vec3f central_gradient(const Shape& shape, Vec3f p) {
  const float h = 1e-3f * shape.scale;
  return Vec3f{shape.value(p + Vec3f{h, 0, 0}) - shape.value(p - Vec3f{h, 0, 0}),
               shape.value(p + Vec3f{0, h, 0}) - shape.value(p - Vec3f{0, h, 0}),
               shape.value(p + Vec3f{0, 0, h}) - shape.value(p - Vec3f{0, 0, h})} /
         (2 * h);
}

TEST(Shapes, ValueIsNearlyASignedDistanceNearTheSurface) {
  std::mt19937 rng(3);
  for (const Kind k : kSmoothKinds) {
    SCOPED_TRACE(name(k));
    const Shape shape{.kind = k, .center = {0.1f, 0.2f, 0.3f}, .scale = 3.0f};
    const Vec3f lo = shape.bounds_min(), hi = shape.bounds_max();
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    int tested = 0;
    for (int i = 0; i < 20000 && tested < 500; ++i) {
      const Vec3f p = lo + Vec3f{(hi.x - lo.x) * u(rng), (hi.y - lo.y) * u(rng), (hi.z - lo.z) * u(rng)};
      if (std::abs(shape.value(p)) > 0.05f * shape.scale) continue;
      const Vec3f g = central_gradient(shape, p);
      EXPECT_GT(norm(g), 0.75f);
      EXPECT_LT(norm(g), 1.05f);
      EXPECT_NEAR(norm(shape.normal(p)), 1.0f, 1e-4f);
      ++tested;
    }
    EXPECT_GT(tested, 100);
  }
}

// Across a crease the gradient jumps: central differences there average the
// two sides' unit gradients, about cos 45 degrees = 0.71 long at the
// right-angled edges of the cylinder and the box; the statue's blends mix its
// parts' gradients (h ga + (1 - h) gb; at the body's foot on the plinth the
// two meet at about 120 degrees, cos 60 degrees = 0.5). Elsewhere |gradient|
// is 1, and it is never above 1 (a distance is 1-Lipschitz). Measured with
// this seed: 99.9 %, 99.5 % and 86 % of the samples near 1; shortest 0.70,
// 0.77 and 0.46.
TEST(Shapes, CreasedShapesValueIsASignedDistanceAwayFromCreases) {
  std::mt19937 rng(5);
  for (const Kind k : kCreasedKinds) {
    SCOPED_TRACE(name(k));
    const bool is_blended = k == Kind::kStatue;
    const Shape shape{.kind = k, .center = {0.1f, 0.2f, 0.3f}, .scale = 3.0f};
    const Vec3f lo = shape.bounds_min(), hi = shape.bounds_max();
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    int tested = 0, unit = 0;
    float shortest = 1;
    for (int i = 0; i < 40000 && tested < 1000; ++i) {
      const Vec3f p = lo + Vec3f{(hi.x - lo.x) * u(rng), (hi.y - lo.y) * u(rng), (hi.z - lo.z) * u(rng)};
      if (std::abs(shape.value(p)) > 0.05f * shape.scale) continue;
      const Vec3f g = central_gradient(shape, p);
      EXPECT_LT(norm(g), 1.02f);
      shortest = std::min(shortest, norm(g));
      unit += norm(g) > 0.99f;
      ++tested;
    }
    EXPECT_GT(tested, 500);
    EXPECT_GT(unit, (is_blended ? 0.8 : 0.98) * tested);
    EXPECT_GT(shortest, is_blended ? 0.4f : 0.65f);
  }
}

TEST(Shapes, CylinderAndBoxValuesAreTheExactDistances) {
  const Vec3f c{1, 2, 3};
  const Shape cyl{.kind = Kind::kCylinder, .center = c, .scale = 2.0f};  // radius 1.2, half height 1.6
  EXPECT_NEAR(cyl.value(c), -1.2f, 1e-5f);                               // nearest: the side
  EXPECT_NEAR(cyl.value(c + Vec3f{0, 1.5f, 0}), -0.1f, 1e-5f);           // nearest: the top
  EXPECT_NEAR(cyl.value(c + Vec3f{2.2f, 0, 0}), 1.0f, 1e-5f);
  EXPECT_NEAR(cyl.value(c + Vec3f{0, -2.0f, 0.5f}), 0.4f, 1e-5f);   // under the bottom face
  EXPECT_NEAR(cyl.value(c + Vec3f{0, 2.0f, 1.5f}), 0.5f, 1e-5f);    // off the rim: hypot(0.3, 0.4)
  EXPECT_LT(cyl.value(c + Vec3f{0.8f, -1.55f, 0.8f}), 0.0f);        // just inside the bottom rim
  EXPECT_GT(cyl.value(c + Vec3f{0.9f, 0, 0.9f}), 0.0f);             // beside the side, off axis
  const Shape box{.kind = Kind::kBox, .center = c, .scale = 1.0f};  // half extents 0.7 x 0.5 x 0.6
  EXPECT_NEAR(box.value(c), -0.5f, 1e-5f);
  EXPECT_NEAR(box.value(c + Vec3f{0.6f, 0, 0}), -0.1f, 1e-5f);
  EXPECT_NEAR(box.value(c + Vec3f{0, -0.8f, 0}), 0.3f, 1e-5f);
  EXPECT_NEAR(box.value(c + Vec3f{1.0f, 0.9f, 0}), 0.5f, 1e-5f);                 // off an edge: hypot(0.3, 0.4)
  EXPECT_NEAR(box.value(c + Vec3f{0.9f, 0.7f, 0.8f}), std::sqrt(0.12f), 1e-5f);  // off a corner
}

TEST(Shapes, StatueIsAPlinthABodyAndAHead) {
  const Shape s{.kind = Kind::kStatue};
  EXPECT_LT(s.value({0.55f, -0.9f, 0.55f}), 0.0f);           // the plinth's corner
  EXPECT_GT(s.value({0.55f, -0.4f, 0.55f}), 0.0f);           // above the plinth's corner: air
  EXPECT_LT(s.value({0, 0, 0}), 0.0f);                       // the body
  EXPECT_LT(s.value({0, 0.85f, 0}), 0.0f);                   // the head
  EXPECT_GT(s.value({0.3f, 0.6f, 0}), 0.0f);                 // beside the head
  EXPECT_GT(s.value({0, 1.0f, 0}), 0.0f);                    // above the head
  EXPECT_NEAR(s.value({0.1f, -1.05f, -0.2f}), 0.1f, 1e-5f);  // under the plinth, its exact distance
  EXPECT_NEAR(s.value({0.2f, -0.9f, 0.1f}), -0.05f, 1e-5f);  // just above the bottom face, inside
}

// The turntable shapes stand on a flat, horizontal face: the mesh's lowest
// vertices fill the footprint in one plane, the shape's lowest bound.
TEST(Shapes, TurntableShapesHaveAFlatBottom) {
  for (const Kind k : kCreasedKinds) {
    SCOPED_TRACE(name(k));
    const Shape shape{.kind = k, .center = {0.2f, -0.3f, 0.1f}, .scale = 0.03f};
    const float voxel = 0.0005f;
    const Mesh m = shape_mesh(shape, voxel);
    ASSERT_FALSE(m.positions.empty());
    float lowest = m.positions.front().y;
    for (const Vec3f p : m.positions) lowest = std::min(lowest, p.y);
    EXPECT_NEAR(lowest, shape.bounds_min().y, 0.01f * voxel);
    // Within a voxel of the lowest: only the plane, and the chamfer of its rim.
    float lo_x = 1e9f, hi_x = -1e9f, lo_z = 1e9f, hi_z = -1e9f;
    std::size_t in_plane = 0, near_plane = 0;
    for (const Vec3f p : m.positions) {
      if (p.y > lowest + voxel) continue;
      ++near_plane;
      if (p.y > lowest + 0.01f * voxel) continue;
      ++in_plane;
      lo_x = std::min(lo_x, p.x);
      hi_x = std::max(hi_x, p.x);
      lo_z = std::min(lo_z, p.z);
      hi_z = std::max(hi_z, p.z);
    }
    EXPECT_GT(in_plane, 0.8 * near_plane);
    // The plane spans the footprint to within about a voxel of its rim.
    const Vec3f lo = shape.bounds_min(), hi = shape.bounds_max();
    EXPECT_LT(lo_x, lo.x + 2 * voxel);
    EXPECT_GT(hi_x, hi.x - 2 * voxel);
    EXPECT_LT(lo_z, lo.z + 2 * voxel);
    EXPECT_GT(hi_z, hi.z - 2 * voxel);
  }
}

TEST(Shapes, SphereValueIsTheExactDistance) {
  const Shape s{.kind = Kind::kSphere, .center = {1, 1, 1}, .scale = 2.0f};
  EXPECT_FLOAT_EQ(s.value({1, 1, 1}), -2.0f);
  EXPECT_FLOAT_EQ(s.value({4, 1, 1}), 1.0f);
  const Vec3f n = s.normal({1, 3.5f, 1});
  EXPECT_NEAR(n.y, 1.0f, 1e-4f);
}

TEST(Shapes, NormalPointsOutward) {
  const Shape s{.kind = Kind::kTorus};
  const Vec3f n = s.normal({1.35f, 0, 0});  // outer equator of the tube
  EXPECT_NEAR(n.x, 1.0f, 1e-3f);
  const Vec3f m = s.normal({0.65f, 0, 0});  // inner equator, facing the hole
  EXPECT_NEAR(m.x, -1.0f, 1e-3f);
}

TEST(Shapes, BoundsHoldTheSurfaceTightly) {
  for (const Kind k : kAllKinds) {
    SCOPED_TRACE(name(k));
    const Shape shape{.kind = k, .center = {0.5f, -0.5f, 2.0f}, .scale = 1.0f};
    const float voxel = 0.02f;
    const Mesh m = shape_mesh(shape, voxel);
    Vec3f lo = m.positions.front(), hi = lo;
    for (const Vec3f p : m.positions)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], p[a]);
        hi[a] = std::max(hi[a], p[a]);
      }
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(lo[a], shape.bounds_min()[a] - 1e-4f);
      EXPECT_LE(hi[a], shape.bounds_max()[a] + 1e-4f);
      EXPECT_LT(lo[a], shape.bounds_min()[a] + 0.06f);
      EXPECT_GT(hi[a], shape.bounds_max()[a] - 0.06f);
    }
  }
}

TEST(Shapes, FitGridLeavesTheMarginOutside) {
  for (const Kind k : kAllKinds) {
    SCOPED_TRACE(name(k));
    const Shape shape{.kind = k, .center = {3, 0, -1}, .scale = 0.5f};
    const float voxel = 0.04f;
    const GridFit fit = fit_grid(shape, voxel, 2);
    for (int a = 0; a < 3; ++a) {
      EXPECT_LE(fit.origin[a], shape.bounds_min()[a] - 2 * voxel + 1e-4f);
      EXPECT_GE(
          fit.origin[a] + voxel * float(fit.dims.x * (a == 0) + fit.dims.y * (a == 1) + fit.dims.z * (a == 2) - 1),
          shape.bounds_max()[a] + 2 * voxel - 1e-4f);
    }
    const std::vector<float> v = sample(shape, fit.dims, fit.origin, voxel);
    const auto at = [&](int x, int y, int z) { return v[(std::size_t(z) * fit.dims.y + y) * fit.dims.x + x]; };
    for (int z = 0; z < fit.dims.z; ++z)
      for (int y = 0; y < fit.dims.y; ++y)
        for (int x = 0; x < fit.dims.x; ++x) {
          const bool border =
              x < 2 || y < 2 || z < 2 || x >= fit.dims.x - 2 || y >= fit.dims.y - 2 || z >= fit.dims.z - 2;
          if (border) {
            ASSERT_GT(at(x, y, z), 0.0f);
          }
        }
  }
}

TEST(Shapes, SampleIsXFastestAtTheGivenOrigin) {
  const Shape s{.kind = Kind::kTorus, .scale = 1.0f};
  const Dims d{5, 4, 3};
  const Vec3f origin{-1.0f, -0.5f, -0.25f};
  const std::vector<float> v = sample(s, d, origin, 0.25f);
  ASSERT_EQ(v.size(), 60u);
  EXPECT_FLOAT_EQ(v[(2 * 4 + 3) * 5 + 4], s.value(origin + Vec3f{4, 3, 2} * 0.25f));
}

TEST(Shapes, PocketSphereHasAHiddenChamberOpenToTheOutside) {
  const Shape s{.kind = Kind::kPocketSphere};
  EXPECT_GT(s.value({0, 0, -0.1f}), 0.0f);           // the chamber is outside the solid
  EXPECT_GT(s.value({0, 0, 0.9f}), 0.0f);            // so is the channel through the mouth
  EXPECT_LT(s.value({0.6f, 0, 0.9f * 0.6f}), 0.0f);  // beside the channel: solid
  EXPECT_LT(s.value({0, 0, -0.8f}), 0.0f);           // below the chamber: solid
  // The chamber is wider than the mouth: a point in the chamber wall's shadow.
  EXPECT_GT(s.value({0.35f, 0, -0.1f}), 0.0f);
  const double sphere_volume = 4.0 / 3.0 * 3.14159265;
  const auto check = check_closed_manifold(shape_mesh(s, 0.03f));
  ASSERT_TRUE(check.is_closed_manifold) << check.problem;
  EXPECT_EQ(check.components, 1u);
  EXPECT_EQ(check.genus, 0);
  EXPECT_LT(check.signed_volume, 0.95 * sphere_volume);  // chamber and channel: about 10%
  EXPECT_GT(check.signed_volume, 0.8 * sphere_volume);
}

TEST(Shapes, InvalidVoxelOrMarginThrowsInputError) {
  const Shape s;
  EXPECT_THROW(fit_grid(s, 0.0f), InputError);
  EXPECT_THROW(fit_grid(s, -1.0f), InputError);
  EXPECT_THROW(fit_grid(s, 0.1f, -1), InputError);
  EXPECT_THROW(fit_grid(s, 1e-9f), InputError);  // far too many samples
  EXPECT_THROW(sample(s, {2, 2, 2}, {}, 0.0f), InputError);
  EXPECT_THROW(shape_mesh(s, std::nanf("")), InputError);
}

}  // namespace
}  // namespace holefill::shapes
