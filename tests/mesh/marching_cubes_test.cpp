#include <gtest/gtest.h>

// Options are written with designated initializers; GCC warns about the
// fields left to their defaults while MarchingCubesOptions::progress has no
// default member initializer.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <set>
#include <tuple>

#include "mesh/detail/mc_table.h"
#include "mesh/mesh.h"
#include "shapes/closed_manifold_check.h"
#include "shapes/shapes.h"

namespace holefill::mesh {
namespace {

using test::check_closed_manifold;

struct Field {
  std::vector<float> values;
  Dims dims;
  float& at(int x, int y, int z) { return values[(static_cast<std::size_t>(z) * dims.y + y) * dims.x + x]; }
};

Mesh contour(const Field& f, const MarchingCubesOptions& opts = {.threads = 1}) {
  return marching_cubes(DenseSampler(f.values, f.dims), opts);
}

enum class Values { kContinuous, kTernary, kQuantised };

Field random_field(Dims dims, Values kind, std::mt19937& rng) {
  Field f{std::vector<float>(static_cast<std::size_t>(dims.count())), dims};
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  std::uniform_int_distribution<int> ternary(-1, 1);
  std::uniform_int_distribution<int> levels(-2, 2);
  for (float& v : f.values) {
    switch (kind) {
      case Values::kContinuous: v = uniform(rng); break;
      case Values::kTernary: v = static_cast<float>(ternary(rng)); break;  // a third exactly at iso 0
      case Values::kQuantised: v = 0.25f * static_cast<float>(levels(rng)); break;
    }
  }
  return f;
}

Field sphere_field(Dims dims, Vec3f centre, float radius) {
  Field f{std::vector<float>(static_cast<std::size_t>(dims.count())), dims};
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x) f.at(x, y, z) = norm(Vec3f{float(x), float(y), float(z)} - centre) - radius;
  return f;
}

void expect_same_mesh(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  EXPECT_TRUE(a.positions == b.positions);
  EXPECT_TRUE(a.triangles == b.triangles);
}

TEST(MarchingCubesTable, EveryCrossedEdgeOfEveryCaseIsUsedByATriangle) {
  const auto& cases = detail::cube_cases();
  for (int mask = 0; mask < 256; ++mask) {
    unsigned crossed = 0;
    for (int e = 0; e < 12; ++e) {
      const auto ends = detail::edge_corners(e);
      if (((mask >> ends[0]) & 1) != ((mask >> ends[1]) & 1)) crossed |= 1u << e;
    }
    unsigned used = 0;
    for (int t = 0; t < cases[mask].tri_count; ++t)
      for (int c = 0; c < 3; ++c)
        if (cases[mask].tris[t][c] < detail::kCentreBase) used |= 1u << cases[mask].tris[t][c];
    EXPECT_EQ(crossed, cases[mask].edge_mask) << "mask " << mask;
    EXPECT_EQ(crossed, used) << "mask " << mask;
  }
}

TEST(MarchingCubes, EverySingleCubeCaseIsAClosedManifold) {
  for (int mask = 0; mask < 256; ++mask) {
    Field f{std::vector<float>(8), {2, 2, 2}};
    for (int c = 0; c < 8; ++c) f.values[c] = ((mask >> c) & 1) ? -1.0f : 1.0f;
    const auto check = check_closed_manifold(contour(f));
    EXPECT_TRUE(check.is_closed_manifold) << "mask " << mask << ": " << check.problem;
    if (mask != 0) {
      EXPECT_GT(check.signed_volume, 0.0) << "mask " << mask;
    }
  }
}

TEST(MarchingCubes, EveryPairOfAdjacentCubesIsAClosedManifold) {
  for (const Dims dims : {Dims{3, 2, 2}, Dims{2, 3, 2}, Dims{2, 2, 3}}) {
    for (int mask = 0; mask < 4096; ++mask) {
      Field f{std::vector<float>(12), dims};
      for (int c = 0; c < 12; ++c) f.values[c] = ((mask >> c) & 1) ? -1.0f : 1.0f;
      const auto check = check_closed_manifold(contour(f));
      ASSERT_TRUE(check.is_closed_manifold) << "mask " << mask << ": " << check.problem;
    }
  }
}

TEST(MarchingCubes, RandomFieldsAreClosedManifolds) {
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<int> size(2, 12);
  int fields = 0;
  for (const Values kind : {Values::kContinuous, Values::kTernary, Values::kQuantised}) {
    for (int i = 0; i < 1000; ++i, ++fields) {
      const Dims dims{size(rng), size(rng), size(rng)};
      const Field f = random_field(dims, kind, rng);
      const Mesh m = contour(f);
      const auto check = check_closed_manifold(m);
      ASSERT_TRUE(check.is_closed_manifold)
          << "field " << fields << " (" << dims.x << "x" << dims.y << "x" << dims.z << "): " << check.problem;
      if (!m.triangles.empty()) {
        EXPECT_GT(check.signed_volume, 0.0) << "field " << fields;
      }
    }
  }
}

TEST(MarchingCubes, CubicRandomFieldsOfEverySizeAreClosedManifolds) {
  std::mt19937 rng(7);
  for (int n = 2; n <= 12; ++n) {
    for (int i = 0; i < 20; ++i) {
      const Field f = random_field({n, n, n}, i % 2 ? Values::kTernary : Values::kContinuous, rng);
      const auto check = check_closed_manifold(contour(f, {.iso = i % 3 == 0 ? 0.5f : 0.0f, .threads = 1}));
      ASSERT_TRUE(check.is_closed_manifold) << n << "^3 field " << i << ": " << check.problem;
    }
  }
}

void expect_one_vertex_per_crossed_edge(const Field& f) {
  const Dims dims = f.dims;
  const Mesh m = contour(f);
  const auto value = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= dims.x || y >= dims.y || z >= dims.z)
      return std::numeric_limits<float>::infinity();
    return f.values[(static_cast<std::size_t>(z) * dims.y + y) * dims.x + x];
  };
  std::map<std::tuple<int, int, int, int>, Vec3f> expected;  // (axis, x, y, z) of lower end
  for (int z = -1; z <= dims.z; ++z)
    for (int y = -1; y <= dims.y; ++y)
      for (int x = -1; x <= dims.x; ++x)
        for (int a = 0; a < 3; ++a) {
          const int p[3] = {x + (a == 0), y + (a == 1), z + (a == 2)};
          const float v0 = value(x, y, z);
          const float v1 = value(p[0], p[1], p[2]);
          if ((v0 < 0) == (v1 < 0)) continue;
          const float t = (std::isinf(v0) || std::isinf(v1))
                              ? 0.5f
                              : std::clamp((0 - v0) / (v1 - v0), kMinCrossingFraction, 1 - kMinCrossingFraction);
          Vec3f q{float(x), float(y), float(z)};
          q[a] += t;
          expected[{a, x, y, z}] = q;
        }
  std::set<std::tuple<int, int, int, int>> seen;
  for (const Vec3f p : m.positions) {
    int integral = 0, axis = -1;
    for (int a = 0; a < 3; ++a) {
      if (p[a] == std::floor(p[a])) {
        ++integral;
      } else {
        axis = a;
      }
    }
    if (integral < 2) continue;  // a cube centre
    ASSERT_EQ(integral, 2) << "a vertex lies on a grid point";
    const std::tuple<int, int, int, int> key{axis, int(std::floor(p.x)), int(std::floor(p.y)), int(std::floor(p.z))};
    ASSERT_TRUE(expected.count(key)) << "vertex on an uncrossed edge";
    EXPECT_TRUE(seen.insert(key).second) << "two vertices on one edge";
    EXPECT_NEAR(norm(p - expected[key]), 0.0f, 1e-5f);
  }
  EXPECT_EQ(seen.size(), expected.size());
}

// Each vertex that lies on a grid edge (two integral coordinates) is that
// edge's linear-interpolation crossing, kept kMinCrossingFraction off both
// ends, one per crossed edge; edges to the outside padding cross halfway;
// the other vertices are cube centres. No vertex is on a grid point, even
// where samples are exactly at the iso level (the ternary field).
TEST(MarchingCubes, OneVertexPerCrossedEdgeAtTheInterpolatedPoint) {
  for (const Values kind : {Values::kContinuous, Values::kTernary}) {
    SCOPED_TRACE(static_cast<int>(kind));
    std::mt19937 rng(99);
    const Dims dims{7, 5, 6};
    expect_one_vertex_per_crossed_edge(random_field(dims, kind, rng));
  }
}

// Sum of cube_euler_x4 over the cubes of the padded grid: four times the
// Euler characteristic that the sample states alone give the surface.
std::int64_t euler_x4_of_states(const Field& f, float iso) {
  const auto inside = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= f.dims.x || y >= f.dims.y || z >= f.dims.z) return false;
    return f.values[(static_cast<std::size_t>(z) * f.dims.y + y) * f.dims.x + x] < iso;
  };
  std::int64_t sum = 0;
  for (int z = -1; z < f.dims.z; ++z)
    for (int y = -1; y < f.dims.y; ++y)
      for (int x = -1; x < f.dims.x; ++x) {
        int mask = 0;
        for (int c = 0; c < 8; ++c)
          if (inside(x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1))) mask |= 1 << c;
        sum += cube_euler_x4()[mask];
      }
  return sum;
}

// Samples exactly at the iso level (a fifth of an integer field, a third
// of a ternary one, the quantized distances of a volume) would put the
// crossings of several edges on one grid point; the vertices stay apart
// and inside their edges, so no face has zero area, and the surface is the
// closed manifold its states give.
TEST(MarchingCubes, SamplesAtTheIsoLevelMakeNoDegenerateFaces) {
  std::mt19937 rng(20250101);
  std::uniform_int_distribution<int> size(2, 10);
  std::uniform_int_distribution<int> integer(-2, 2);
  int fields = 0;
  for (const float iso : {0.0f, 1.0f}) {
    for (int i = 0; i < 300; ++i, ++fields) {
      const Dims dims{size(rng), size(rng), size(rng)};
      Field f = random_field(dims, i % 3 == 0 ? Values::kTernary : Values::kQuantised, rng);
      if (i % 3 == 2)
        for (float& v : f.values) v = static_cast<float>(integer(rng));
      const Mesh m = contour(f, {.iso = iso, .threads = 1});
      SCOPED_TRACE(testing::Message() << "field " << fields << " (" << dims.x << "x" << dims.y << "x" << dims.z
                                      << ", iso " << iso << ")");
      const TopologyReport report = topology_report(m);
      ASSERT_EQ(report.degenerate_faces, 0u);
      const auto check = check_closed_manifold(m);
      ASSERT_TRUE(check.is_closed_manifold) << check.problem;
      EXPECT_EQ(4 * check.euler, euler_x4_of_states(f, iso));
      std::set<std::tuple<float, float, float>> distinct;
      for (const Vec3f p : m.positions) distinct.insert({p.x, p.y, p.z});
      EXPECT_EQ(distinct.size(), m.positions.size()) << "two vertices coincide";
    }
  }
}

// A sphere whose distances are rounded to a quarter voxel has many samples
// exactly on it: still one closed genus-0 surface of the right volume,
// without zero-area faces.
TEST(MarchingCubes, QuantizedSphereIsOneGenusZeroSurfaceWithoutDegenerateFaces) {
  const float r = 8.6f;
  Field f = sphere_field({22, 22, 22}, {10.5f, 10.0f, 10.25f}, r);
  std::size_t on_surface = 0;
  for (float& v : f.values) {
    v = std::round(v * 4.0f) / 4.0f;
    on_surface += v == 0.0f;
  }
  ASSERT_GT(on_surface, 100u);
  const Mesh m = contour(f);
  const TopologyReport report = topology_report(m);
  EXPECT_EQ(report.degenerate_faces, 0u);
  EXPECT_TRUE(report.is_closed);
  EXPECT_EQ(report.components, 1u);
  EXPECT_EQ(report.genus, 0);
  const auto check = check_closed_manifold(m);
  ASSERT_TRUE(check.is_closed_manifold) << check.problem;
  const double volume = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(check.signed_volume, volume, 0.03 * volume);
}

TEST(MarchingCubes, SphereFacesOutwardWithTheRightVolume) {
  const float r = 9.3f;
  const Field f = sphere_field({24, 24, 24}, {11.4f, 11.7f, 11.1f}, r);
  const Mesh m = contour(f);
  const auto check = check_closed_manifold(m);
  ASSERT_TRUE(check.is_closed_manifold) << check.problem;
  EXPECT_EQ(check.components, 1u);
  EXPECT_EQ(check.genus, 0);
  const double volume = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(check.signed_volume, volume, 0.02 * volume);
  for (const auto& t : m.triangles) {
    const Vec3f a = m.positions[t[0]], b = m.positions[t[1]], c = m.positions[t[2]];
    const Vec3f centroid = (a + b + c) / 3.0f - Vec3f{11.4f, 11.7f, 11.1f};
    ASSERT_GE(dot(cross(b - a, c - a), centroid), 0.0f);
  }
}

TEST(MarchingCubes, SphereVerticesLieOnTheSurfaceWithinAFractionOfAVoxel) {
  const Vec3f centre{10.2f, 9.9f, 10.6f};
  const float r = 7.7f;
  const Field f = sphere_field({22, 21, 23}, centre, r);
  const Vec3f origin{-3.0f, 1.5f, 0.25f};
  const float voxel = 0.5f;
  const Mesh m = contour(f, {.origin = origin, .voxel_size = voxel, .threads = 1});
  ASSERT_FALSE(m.positions.empty());
  for (const Vec3f p : m.positions) {
    const Vec3f index = (p - origin) / voxel;  // back to voxel units
    EXPECT_LT(std::abs(norm(index - centre) - r), 0.05f);
  }
}

TEST(MarchingCubes, SameMeshForOneAndSeveralThreads) {
  std::mt19937 rng(5);
  const Field random = random_field({23, 19, 70}, Values::kTernary, rng);
  Field bumpy = sphere_field({40, 41, 57}, {20, 20, 28}, 16);
  for (std::size_t i = 0; i < bumpy.values.size(); ++i) bumpy.values[i] += 1.5f * std::sin(0.37f * float(i));
  for (const Field* f : std::array<const Field*, 2>{&random, &bumpy}) {
    const Mesh one = contour(*f, {.threads = 1});
    ASSERT_FALSE(one.triangles.empty());
    for (const int threads : {2, 3, 0}) {
      SCOPED_TRACE(threads);
      expect_same_mesh(one, contour(*f, {.threads = threads}));
    }
  }
}

TEST(MarchingCubes, FieldInsideEverywhereGivesTheClosedGridBox) {
  Field f{std::vector<float>(5 * 4 * 3, -1.0f), {5, 4, 3}};
  const auto check = check_closed_manifold(contour(f));
  ASSERT_TRUE(check.is_closed_manifold) << check.problem;
  EXPECT_EQ(check.components, 1u);
  EXPECT_EQ(check.genus, 0);
  // Crossings to the padding lie halfway out; corners and edges are chamfered.
  EXPECT_LT(check.signed_volume, 5.0 * 4.0 * 3.0);
  EXPECT_GT(check.signed_volume, 4.0 * 3.0 * 2.0);
}

TEST(MarchingCubes, FieldOutsideEverywhereGivesNoFaces) {
  Field f{std::vector<float>(64, 0.0f), {4, 4, 4}};  // at the iso level counts as outside
  EXPECT_TRUE(contour(f).triangles.empty());
  EXPECT_TRUE(contour(f).positions.empty());
}

TEST(MarchingCubes, EmptyGridGivesAnEmptyMesh) {
  const Mesh m = marching_cubes(DenseSampler({}, {0, 5, 5}));
  EXPECT_TRUE(m.positions.empty());
  EXPECT_TRUE(m.triangles.empty());
}

TEST(MarchingCubes, CubesWithANanCornerEmitNoFaces) {
  Field f = sphere_field({16, 16, 16}, {7.5f, 7.5f, 7.5f}, 5.2f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int z = 9; z < 16; ++z)
    for (int y = 0; y < 16; ++y)
      for (int x = 8; x < 16; ++x) f.at(x, y, z) = nan;
  const Mesh m = contour(f);
  ASSERT_FALSE(m.triangles.empty());
  // Cubes touching a NaN sample have lower corner x >= 7 and z >= 8 (grid
  // units); a face there would have its centroid in x > 7 and z > 8.
  for (const auto& t : m.triangles) {
    const Vec3f c = (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0f;
    ASSERT_FALSE(c.x > 7.0f && c.z > 8.0f) << "face in a cube with a NaN corner";
  }
  const auto check = check_closed_manifold(m);
  EXPECT_FALSE(check.is_closed_manifold);  // open where the data is missing
  EXPECT_EQ(check.unreferenced_vertices, 0u);
}

TEST(MarchingCubes, AllNanFieldGivesNoFaces) {
  Field f{std::vector<float>(27, std::numeric_limits<float>::quiet_NaN()), {3, 3, 3}};
  const Mesh m = contour(f);
  EXPECT_TRUE(m.triangles.empty());
  EXPECT_TRUE(m.positions.empty());
}

class CountingSampler final : public ScalarSampler {
 public:
  explicit CountingSampler(Field f) : f_(std::move(f)), calls_(f_.dims.y * f_.dims.z) {}
  Dims dims() const override { return f_.dims; }
  void sample_row(int y, int z, std::span<float> out) const override {
    calls_[z * f_.dims.y + y].fetch_add(1);
    const auto* row = f_.values.data() + (static_cast<std::size_t>(z) * f_.dims.y + y) * f_.dims.x;
    std::copy(row, row + f_.dims.x, out.begin());
  }
  int max_calls() const {
    int m = 0;
    for (const auto& c : calls_) m = std::max(m, c.load());
    return m;
  }
  int min_calls() const {
    int m = 1 << 30;
    for (const auto& c : calls_) m = std::min(m, c.load());
    return m;
  }

 private:
  Field f_;
  mutable std::vector<std::atomic<int>> calls_;
};

TEST(MarchingCubes, EachRowIsSampledAtMostTwice) {
  const CountingSampler sampler(sphere_field({30, 20, 90}, {15, 10, 45}, 9));
  const Mesh m = marching_cubes(sampler, {.threads = 2});
  EXPECT_FALSE(m.triangles.empty());
  EXPECT_GE(sampler.min_calls(), 1);
  EXPECT_LE(sampler.max_calls(), 2);
}

TEST(MarchingCubes, ProgressIsReportedUpToOne) {
  const Field f = sphere_field({12, 12, 40}, {6, 6, 20}, 5);
  double last = 0;
  int calls = 0;
  contour(f, {.threads = 2, .progress = [&](std::string_view stage, double fraction) {
                EXPECT_EQ(stage, "extract");
                EXPECT_GE(fraction, last);
                last = fraction;
                ++calls;
              }});
  EXPECT_GT(calls, 0);
  EXPECT_EQ(last, 1.0);
}

TEST(MarchingCubes, InvalidOptionsThrowInputError) {
  const Field f = sphere_field({4, 4, 4}, {2, 2, 2}, 1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(contour(f, {.voxel_size = 0.0f}), InputError);
  EXPECT_THROW(contour(f, {.voxel_size = -1.0f}), InputError);
  EXPECT_THROW(contour(f, {.voxel_size = nan}), InputError);
  EXPECT_THROW(contour(f, {.iso = nan}), InputError);
  EXPECT_THROW(contour(f, {.origin = {nan, 0, 0}}), InputError);
  EXPECT_THROW(contour(f, {.threads = -1}), InputError);
  EXPECT_THROW(DenseSampler(f.values, {4, 4, 5}), InputError);
  EXPECT_THROW(DenseSampler({}, {-1, 0, 0}), InputError);
}

TEST(MarchingCubes, InvalidVoxelSizeMessageNamesTheField) {
  const Field f = sphere_field({4, 4, 4}, {2, 2, 2}, 1);
  try {
    contour(f, {.voxel_size = -2.0f});
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("voxel_size"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace holefill::mesh
