// The virtual scanner on known shapes: a sphere, two parallel squares, and an
// upright cylinder and a box standing on a turntable.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "scan/scan.h"
#include "scan_test_util.h"

namespace holefill::scan {
namespace {

constexpr float kRadius = 0.05f;
const Vec3f kCenter{0.01f, 0.02f, -0.03f};
constexpr float kSpacing = 0.001f;
// An icosphere of 5120 faces lies within about 6e-5 m of the true sphere at
// this radius (its largest faces); allow a little more for round-off.
constexpr float kTessellation = 1e-4f;

const Mesh& sphere() {
  static const Mesh mesh = testing::icosphere(kRadius, kCenter, 4);
  return mesh;
}

float radial_error(const SimulatedScan& s, Vec3f p_scan) {
  return norm(s.to_world.to_world(p_scan) - kCenter) - kRadius;
}

TEST(ScanSimulate, SpherePointsLieOnTheSphere) {
  const auto scans = simulate(sphere(), {.views = 8, .spacing_m = kSpacing});
  ASSERT_EQ(scans.size(), 8u);
  for (const SimulatedScan& s : scans) {
    // A hemisphere of radius 50 samples minus grazing angles: most of pi 50^2.
    EXPECT_GT(s.scan.points.size(), 6000u);
    for (const Vec3f& p : s.scan.points) ASSERT_LT(std::abs(radial_error(s, p)), kTessellation);
  }
}

TEST(ScanSimulate, ScannerSeesTheSideFacingIt) {
  const auto scans = simulate(sphere(), {.views = 5, .spacing_m = kSpacing});
  for (const SimulatedScan& s : scans) {
    const Vec3f towards_scanner = s.true_to_world.direction_to_world({0, 0, 1});
    for (const Vec3f& p : s.scan.points) ASSERT_GT(dot(s.to_world.to_world(p) - kCenter, towards_scanner), 0);
  }
}

TEST(ScanSimulate, NoisyPointsLieOnTheSphereWithinTheNoise) {
  const float sigma = 2e-4f;
  const auto scans = simulate(sphere(), {.views = 4, .spacing_m = kSpacing, .noise_sigma_m = sigma});
  double sum2 = 0;
  std::size_t n = 0;
  for (const SimulatedScan& s : scans)
    for (const Vec3f& p : s.scan.points) {
      const float e = radial_error(s, p);
      ASSERT_LT(std::abs(e), 6 * sigma + kTessellation);
      sum2 += double{e} * e;
      ++n;
    }
  const double rms = std::sqrt(sum2 / n);
  EXPECT_GT(rms, 0.5 * sigma);
  EXPECT_LT(rms, 1.2 * sigma);
}

TEST(ScanSimulate, ViewsAgreeInTheWorldFrame) {
  const auto scans = simulate(sphere(), {.views = 8, .spacing_m = kSpacing});
  testing::PointHash others(2 * kSpacing);
  for (std::size_t v = 1; v < scans.size(); ++v)
    for (const Vec3f& p : scans[v].scan.points) others.insert(scans[v].to_world.to_world(p));
  std::size_t near = 0;
  for (const Vec3f& p : scans[0].scan.points) near += others.has_point_within(scans[0].to_world.to_world(p));
  EXPECT_GT(static_cast<double>(near) / scans[0].scan.points.size(), 0.95);
}

TEST(ScanSimulate, SameSeedGivesTheSameScans) {
  const SimOptions opts{.views = 3, .spacing_m = 0.002f, .noise_sigma_m = 1e-4f, .seed = 7};
  const auto a = simulate(sphere(), opts);
  const auto b = simulate(sphere(), opts);
  SimOptions other = opts;
  other.seed = 8;
  const auto c = simulate(sphere(), other);
  for (std::size_t v = 0; v < a.size(); ++v) {
    EXPECT_EQ(a[v].scan.points, b[v].scan.points);
    EXPECT_EQ(a[v].scan.grid, c[v].scan.grid);
    EXPECT_NE(a[v].scan.points, c[v].scan.points);
  }
}

TEST(ScanSimulate, MisalignmentMovesOnlyTheWrittenTransform) {
  const SimOptions exact{.views = 4, .spacing_m = 0.002f};
  SimOptions off = exact;
  off.misalign_translation_m = 0.001f;
  off.misalign_rotation_rad = 0.01f;
  const auto a = simulate(sphere(), exact);
  const auto b = simulate(sphere(), off);
  for (std::size_t v = 0; v < a.size(); ++v) {
    EXPECT_EQ(a[v].scan.points, b[v].scan.points);
    EXPECT_EQ(a[v].true_to_world.q, b[v].true_to_world.q);
    // The written pose moves the scan by about the misalignment.
    float moved = 0;
    for (const Vec3f& p : b[v].scan.points)
      moved = std::max(moved, norm(b[v].to_world.to_world(p) - b[v].true_to_world.to_world(p)));
    EXPECT_GT(moved, 1e-5f);
    EXPECT_LT(moved, 0.01f);
  }
}

TEST(ScanSimulate, TurntableLayoutIsARingPlusTopAndBottom) {
  const auto scans = simulate(sphere(), {.views = 6, .layout = ViewLayout::kTurntable, .spacing_m = 0.004f});
  ASSERT_EQ(scans.size(), 6u);
  for (std::size_t v = 0; v < 4; ++v) EXPECT_NEAR(scans[v].true_to_world.direction_to_world({0, 0, 1}).y, 0, 1e-6f);
  EXPECT_NEAR(scans[4].true_to_world.direction_to_world({0, 0, 1}).y, 1, 1e-6f);
  EXPECT_NEAR(scans[5].true_to_world.direction_to_world({0, 0, 1}).y, -1, 1e-6f);
}

// Two parallel squares facing +z: the near one (z = 0.1, half size 0.5)
// hides the centre of the far one (z = 0, half size 1) from a scanner on +z.
Mesh two_squares() {
  Mesh m;
  for (auto [h, z] : {std::pair{1.0f, 0.0f}, std::pair{0.5f, 0.1f}}) {
    const auto base = static_cast<uint32_t>(m.positions.size());
    m.positions.insert(m.positions.end(), {{-h, -h, z}, {h, -h, z}, {h, h, z}, {-h, h, z}});
    m.triangles.push_back({base, base + 1, base + 2});
    m.triangles.push_back({base, base + 2, base + 3});
  }
  return m;
}

TEST(ScanSimulate, OcclusionHidesTheFarSurfaceBehindTheNearOne) {
  // One turntable view looks along world -z; a spacing of 1/32 m puts
  // samples exactly on the squares' edges.
  const auto scans =
      simulate(two_squares(), {.views = 1, .layout = ViewLayout::kTurntable, .spacing_m = 0.03125f, .margin_cells = 0});
  ASSERT_EQ(scans.size(), 1u);
  const SimulatedScan& s = scans[0];
  EXPECT_EQ(s.scan.cols, 65);
  EXPECT_EQ(s.scan.rows, 65);
  std::size_t near = 0, far = 0;
  for (const Vec3f& p_scan : s.scan.points) {
    const Vec3f p = s.to_world.to_world(p_scan);
    const bool covered = std::abs(p.x) <= 0.5f + 1e-4f && std::abs(p.y) <= 0.5f + 1e-4f;
    if (covered) {
      ASSERT_NEAR(p.z, 0.1f, 1e-5f) << p.x << " " << p.y;
      ++near;
    } else {
      ASSERT_NEAR(p.z, 0.0f, 1e-5f) << p.x << " " << p.y;
      ++far;
    }
  }
  EXPECT_EQ(near, 33u * 33u);
  EXPECT_EQ(far, 65u * 65u - 33u * 33u);
}

void expect_round_trip(ScanFormat format) {
  testing::TempDir dir("sim");
  const auto scans = simulate(sphere(), {.views = 3,
                                         .spacing_m = 0.002f,
                                         .noise_sigma_m = 1e-4f,
                                         .misalign_translation_m = 1e-3f,
                                         .misalign_rotation_rad = 0.01f});
  write_scans(dir.path() / "out", scans, format);
  const auto loaded = load_scans(dir.path() / "out" / "scans.conf");
  ASSERT_EQ(loaded.size(), scans.size());
  for (std::size_t v = 0; v < scans.size(); ++v) {
    EXPECT_EQ(loaded[v].scan.name, "scan_" + std::to_string(v) + ".ply");
    EXPECT_EQ(loaded[v].scan.cols, scans[v].scan.cols);
    EXPECT_EQ(loaded[v].scan.rows, scans[v].scan.rows);
    EXPECT_EQ(loaded[v].scan.grid, scans[v].scan.grid);
    EXPECT_EQ(loaded[v].scan.points, scans[v].scan.points);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(loaded[v].to_world.t[k], scans[v].to_world.t[k], 1e-7f);
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(loaded[v].to_world.q[k], scans[v].to_world.q[k], 1e-6f);
    EXPECT_GT(loaded[v].mesh.mesh.face_count(), loaded[v].scan.points.size());
  }
}

TEST(ScanWriteScans, BinaryScansLoadBackUnchanged) { expect_round_trip(ScanFormat::kBinary); }

TEST(ScanWriteScans, AsciiScansLoadBackUnchanged) { expect_round_trip(ScanFormat::kAscii); }

TEST(ScanSimulate, TriangulatedSimulatedScanFacesTheScanner) {
  const auto scans = simulate(sphere(), {.views = 2, .spacing_m = kSpacing});
  const ScanMesh m = triangulate(scans[0].scan);
  EXPECT_GT(m.mesh.face_count(), 10000u);
  for (std::size_t i = 0; i < m.normals.size(); ++i) {
    // Vertex normals agree with the sphere's outward normal (isolated
    // grazing points, in no triangle, have confidence 0 and no normal).
    if (m.confidence[i] == 0) continue;
    const Vec3f truth = normalized(scans[0].to_world.to_world(m.mesh.positions[i]) - kCenter);
    ASSERT_GT(dot(scans[0].to_world.direction_to_world(m.normals[i]), truth), 0.9f);
  }
}

TEST(ScanSimulate, BadInputIsAnInputError) {
  EXPECT_THROW(simulate(Mesh{}, {}), InputError);
  EXPECT_THROW(simulate(sphere(), {.views = 0}), InputError);
  EXPECT_THROW(simulate(sphere(), {.spacing_m = -1}), InputError);
  EXPECT_THROW(simulate(sphere(), {.spacing_m = 1e-7f}), InputError);
  Mesh broken = sphere();
  broken.triangles[3][1] = 999999;
  EXPECT_THROW(simulate(broken, {}), InputError);
}

TEST(ScanSimulate, NoDataCapLeavesAHoleWhereAskedAndOnlyThere) {
  const Vec3f up = normalized(Vec3f{0.3f, 1.0f, -0.2f});
  const float half_angle = 40;
  const auto capped = simulate(
      sphere(),
      {.views = 12, .spacing_m = kSpacing, .no_data_caps = {{.direction = up * 5.0f, .half_angle_deg = half_angle}}});
  const auto full = simulate(sphere(), {.views = 12, .spacing_m = kSpacing});
  const float cos_cap = std::cos(half_angle * 3.14159265f / 180);
  std::size_t near_rim = 0, capped_points = 0, full_points = 0;
  for (std::size_t v = 0; v < capped.size(); ++v) {
    for (const Vec3f& p : capped[v].scan.points) {
      const float c = dot(normalized(capped[v].to_world.to_world(p) - kCenter), up);
      ASSERT_LT(c, cos_cap + 1e-4f);
      near_rim += c > std::cos((half_angle + 5) * 3.14159265f / 180);
    }
    capped_points += capped[v].scan.points.size();
    full_points += full[v].scan.points.size();
  }
  EXPECT_GT(near_rim, 0u);  // the surface right outside the cap is still seen
  // A 40 degree cap is (1 - cos 40) / 2 = 11.7 % of the sphere.
  const double lost = 1.0 - static_cast<double>(capped_points) / static_cast<double>(full_points);
  EXPECT_GT(lost, 0.07);
  EXPECT_LT(lost, 0.17);
  EXPECT_THROW(simulate(sphere(), {.no_data_caps = {{.direction = {}, .half_angle_deg = 10}}}), InputError);
  EXPECT_THROW(simulate(sphere(), {.no_data_caps = {{.direction = up, .half_angle_deg = 0}}}), InputError);
}

// ---------------------------------------------------------------------------
// The turntable: a solid half-space under the object that blocks lines of
// sight and returns nothing.

constexpr float kCylRadius = 0.03f;
constexpr float kCylHalfHeight = 0.025f;
const Vec3f kCylCenter{0.01f, 0.02f, -0.03f};
constexpr float kTableSpacing = 0.0005f;
// Float round-off of the world positions of points, metres.
constexpr float kRoundOff = 1e-6f;

// An upright cylinder (axis y, 256 sides, outward CCW): flat ends whose rims
// are sharp edges.
Mesh cylinder(float radius, float half_height, Vec3f c, int sides = 256) {
  Mesh m;
  for (float y : {-half_height, half_height})
    for (int i = 0; i < sides; ++i) {
      const double a = 2 * std::numbers::pi * i / sides;
      m.positions.push_back(
          c + Vec3f{radius * static_cast<float>(std::cos(a)), y, radius * static_cast<float>(std::sin(a))});
    }
  const auto n = static_cast<uint32_t>(sides);
  const uint32_t bottom = 2 * n, top = 2 * n + 1;
  m.positions.push_back(c + Vec3f{0, -half_height, 0});
  m.positions.push_back(c + Vec3f{0, half_height, 0});
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t j = (i + 1) % n;
    m.triangles.push_back({i, n + j, j});  // side, outward
    m.triangles.push_back({i, n + i, n + j});
    m.triangles.push_back({bottom, i, j});  // facing -y
    m.triangles.push_back({top, n + j, n + i});
  }
  return m;
}

// An axis-aligned box about c, half extents h, outward CCW.
Mesh box(Vec3f h, Vec3f c) {
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.push_back(c + Vec3f{(i & 1) ? h.x : -h.x, (i & 2) ? h.y : -h.y, (i & 4) ? h.z : -h.z});
  const std::array<std::array<uint32_t, 4>, 6> quads = {
      {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

struct WorldPoint {
  Vec3f p;
  std::size_t view;
};

std::vector<WorldPoint> world_points(const std::vector<SimulatedScan>& scans) {
  std::vector<WorldPoint> out;
  for (std::size_t v = 0; v < scans.size(); ++v)
    for (const Vec3f& p : scans[v].scan.points) out.push_back({scans[v].to_world.to_world(p), v});
  return out;
}

// Points of the cylinder's bottom face, away from its rim.
std::size_t bottom_face_points(const std::vector<WorldPoint>& points) {
  const float bottom = kCylCenter.y - kCylHalfHeight;
  std::size_t n = 0;
  for (const WorldPoint& w : points) {
    const float r = std::hypot(w.p.x - kCylCenter.x, w.p.z - kCylCenter.z);
    n += std::abs(w.p.y - bottom) < 1e-5f && r < kCylRadius - 4 * kTableSpacing;
  }
  return n;
}

TEST(ScanTurntable, NothingBelowTheTableAndNoBottomFaceInAnyView) {
  const Mesh mesh = cylinder(kCylRadius, kCylHalfHeight, kCylCenter);
  const float table = kCylCenter.y - kCylHalfHeight;  // --turntable 0
  for (const ViewLayout layout : {ViewLayout::kFibonacci, ViewLayout::kTurntable}) {
    SCOPED_TRACE(layout == ViewLayout::kFibonacci ? "fibonacci" : "turntable");
    const SimOptions free{.views = 12, .layout = layout, .spacing_m = kTableSpacing};
    SimOptions on_table = free;
    on_table.turntable_height_m = 0.0f;
    // Without the table some view sees the bottom face: the check below can fail.
    EXPECT_GT(bottom_face_points(world_points(simulate(mesh, free))), 1000u);
    const auto scans = simulate(mesh, on_table);
    ASSERT_EQ(scans.size(), 12u);
    const std::vector<WorldPoint> points = world_points(scans);
    EXPECT_EQ(bottom_face_points(points), 0u);
    float lowest_side = std::numeric_limits<float>::max();
    for (const WorldPoint& w : points) {
      ASSERT_GE(w.p.y, table - kRoundOff) << "view " << w.view;
      const float r = std::hypot(w.p.x - kCylCenter.x, w.p.z - kCylCenter.z);
      if (std::abs(r - kCylRadius) < 1e-4f) lowest_side = std::min(lowest_side, w.p.y);
    }
    // The sides are still seen down to the table: the lowest row of samples
    // above it in the horizontal views (Fibonacci: within a few samples).
    EXPECT_LT(lowest_side, table + (layout == ViewLayout::kTurntable ? 1.01f : 4.0f) * kTableSpacing);
    // Views that look up from below the horizontal come from under the table.
    for (const SimulatedScan& s : scans) {
      if (s.true_to_world.direction_to_world({0, 0, 1}).y < -1e-3f) {
        EXPECT_TRUE(s.scan.points.empty());
      }
    }
  }
}

TEST(ScanTurntable, ARaisedTableHidesTheBottomOfTheSidesAndKeepsTheRest) {
  const Vec3f half{0.02f, 0.015f, 0.025f};
  const Vec3f c{-0.01f, 0.03f, 0.005f};
  const float height = 0.004f;  // the table's top 4 mm above the box's bottom
  const float table = c.y - half.y + height;
  const auto scans = simulate(box(half, c), {.views = 10,
                                             .layout = ViewLayout::kTurntable,
                                             .spacing_m = kTableSpacing,
                                             .turntable_height_m = height,
                                             .elevation_deg = 20});
  std::size_t just_above = 0, top = 0;
  for (const WorldPoint& w : world_points(scans)) {
    ASSERT_GE(w.p.y, table - kRoundOff) << "view " << w.view;
    just_above += w.p.y < table + 2 * kTableSpacing;
    top += std::abs(w.p.y - (c.y + half.y)) < 1e-5f;
  }
  EXPECT_GT(just_above, 100u);  // the sides right above the table are seen
  EXPECT_GT(top, 1000u);
}

TEST(ScanTurntable, TurntableLayoutWithATableHasNoBottomView) {
  const Mesh mesh = cylinder(kCylRadius, kCylHalfHeight, kCylCenter, 32);
  for (const float elevation : {0.0f, 25.0f}) {
    const auto scans = simulate(mesh, {.views = 6,
                                       .layout = ViewLayout::kTurntable,
                                       .spacing_m = 0.002f,
                                       .turntable_height_m = 0.0f,
                                       .elevation_deg = elevation});
    ASSERT_EQ(scans.size(), 6u);
    const float ring_y = std::sin(elevation * std::numbers::pi_v<float> / 180);
    for (std::size_t v = 0; v < 5; ++v) {
      EXPECT_NEAR(scans[v].true_to_world.direction_to_world({0, 0, 1}).y, ring_y, 1e-6f) << v;
      EXPECT_FALSE(scans[v].scan.points.empty()) << v;
    }
    EXPECT_NEAR(scans[5].true_to_world.direction_to_world({0, 0, 1}).y, 1, 1e-6f);
  }
}

TEST(ScanTurntable, BadHeightOrElevationIsAnInputError) {
  const Mesh mesh = cylinder(kCylRadius, kCylHalfHeight, kCylCenter, 16);
  for (const float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                          -std::numeric_limits<float>::infinity()})
    EXPECT_THROW(simulate(mesh, {.turntable_height_m = bad}), InputError);
  EXPECT_THROW(simulate(mesh, {.layout = ViewLayout::kTurntable, .elevation_deg = 90}), InputError);
  EXPECT_THROW(simulate(mesh, {.layout = ViewLayout::kTurntable, .elevation_deg = std::nanf("")}), InputError);
}

}  // namespace
}  // namespace holefill::scan
