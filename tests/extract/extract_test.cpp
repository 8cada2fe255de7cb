#include "extract/extract.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "mesh/mesh.h"
#include "ops/ops.h"
#include "shapes/shapes.h"
#include "synth/synth.h"

namespace holefill::extract {
namespace {

using volume::Element;
using volume::State;

synth::SynthOptions full_coverage(shapes::Kind kind, float voxel) {
  synth::SynthOptions o;
  o.shape = kind;
  o.voxel = voxel;
  o.views = 40;
  return o;
}

mesh::TopologyReport report_of(const volume::Volume& vol, Fill fill) {
  return mesh::topology_report(extract_mesh(vol, {.fill = fill}));
}

void expect_closed_genus(const mesh::TopologyReport& r, std::int64_t genus) {
  EXPECT_TRUE(r.is_manifold);
  EXPECT_TRUE(r.is_closed);
  EXPECT_EQ(r.components, 1u);
  ASSERT_TRUE(r.genus.has_value());
  EXPECT_EQ(*r.genus, genus);
}

TEST(ExtractSampleValue, MapsStatesAsDocumented) {
  const Element seen = Element::seen(-0.75f, 1.0f, {0, 0, 1});
  EXPECT_FLOAT_EQ(sample_value(seen, Fill::kNone), -0.75f);
  EXPECT_FLOAT_EQ(sample_value(seen, Fill::kVrip), -0.75f);
  EXPECT_TRUE(std::isnan(sample_value(Element::empty(), Fill::kNone)));
  EXPECT_TRUE(std::isnan(sample_value(Element::unseen(), Fill::kNone)));
  EXPECT_FLOAT_EQ(sample_value(Element::empty(), Fill::kVrip), kHoleFillDistanceVoxels);
  EXPECT_FLOAT_EQ(sample_value(Element::unseen(), Fill::kVrip), -kHoleFillDistanceVoxels);
}

TEST(ExtractParseFill, AcceptsNamesAndRejectsOthers) {
  EXPECT_EQ(parse_fill("none"), Fill::kNone);
  EXPECT_EQ(parse_fill("vrip"), Fill::kVrip);
  EXPECT_THROW(parse_fill("volfill"), InputError);
}

TEST(ExtractMesh, VripSphereIsClosedWithGenusZero) {
  expect_closed_genus(report_of(synth::synthesize(full_coverage(shapes::Kind::kSphere, 0.06f)), Fill::kVrip), 0);
}

TEST(ExtractMesh, VripTorusIsClosedWithGenusOne) {
  expect_closed_genus(report_of(synth::synthesize(full_coverage(shapes::Kind::kTorus, 0.05f)), Fill::kVrip), 1);
}

TEST(ExtractMesh, VripDoubleTorusIsClosedWithGenusTwo) {
  expect_closed_genus(report_of(synth::synthesize(full_coverage(shapes::Kind::kDoubleTorus, 0.04f)), Fill::kVrip), 2);
}

// Where the eight voxels of a marching cube are SEEN the vertex comes from
// stored distances alone, so it must lie on the shape within half a voxel.
TEST(ExtractMesh, VerticesInSeenCubesLieWithinHalfAVoxelOfTheSurface) {
  const synth::SynthOptions o = full_coverage(shapes::Kind::kTorus, 0.05f);
  const volume::Volume vol = synth::synthesize(o);
  const shapes::Shape shape = synth::synth_shape(o);
  const Mesh m = extract_mesh(vol, {.fill = Fill::kVrip});
  const Dims d = vol.dims();
  std::vector<Element> all(static_cast<std::size_t>(d.count()));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y)
      vol.read_line(y, z, std::span<Element>(all.data() + (std::size_t(z) * d.y + y) * d.x, d.x));
  auto seen = [&](int x, int y, int z) {
    return x >= 0 && y >= 0 && z >= 0 && x < d.x && y < d.y && z < d.z &&
           all[(std::size_t(z) * d.y + y) * d.x + x].state == State::kSeen;
  };
  const auto origin = vol.origin_m();
  std::size_t checked = 0;
  double worst = 0;
  for (const Vec3f& p : m.positions) {
    const int x = static_cast<int>(std::floor((p.x - origin[0]) / o.voxel));
    const int y = static_cast<int>(std::floor((p.y - origin[1]) / o.voxel));
    const int z = static_cast<int>(std::floor((p.z - origin[2]) / o.voxel));
    bool all_seen = true;
    for (int c = 0; c < 8; ++c) all_seen = all_seen && seen(x + (c & 1), y + ((c >> 1) & 1), z + (c >> 2));
    if (!all_seen) continue;
    ++checked;
    worst = std::max(worst, std::fabs(double(shape.value(p))) / o.voxel);
  }
  EXPECT_GT(checked, m.positions.size() * 9 / 10);
  EXPECT_LE(worst, 0.5) << "worst distance in voxels";
}

TEST(ExtractMesh, PositionsAreInWorldMetres) {
  const synth::SynthOptions o = full_coverage(shapes::Kind::kSphere, 0.06f);
  const Mesh m = extract_mesh(synth::synthesize(o), {});
  ASSERT_FALSE(m.positions.empty());
  Vec3f lo = m.positions[0], hi = lo;
  for (const Vec3f& p : m.positions)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  const shapes::Shape shape = synth::synth_shape(o);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(lo[a], shape.bounds_min()[a], o.voxel);
    EXPECT_NEAR(hi[a], shape.bounds_max()[a], o.voxel);
  }
}

TEST(ExtractMesh, ThreadCountDoesNotChangeTheMesh) {
  const volume::Volume vol = synth::synthesize(full_coverage(shapes::Kind::kTorus, 0.06f));
  const Mesh one = extract_mesh(vol, {.threads = 1});
  const Mesh two = extract_mesh(vol, {.threads = 2});
  EXPECT_EQ(one.positions, two.positions);
  EXPECT_EQ(one.triangles, two.triangles);
}

TEST(ExtractMesh, NegativeThreadsThrowInputError) {
  const volume::Volume vol({4, 4, 4}, 1.0, {0, 0, 0});
  EXPECT_THROW(extract_mesh(vol, {.threads = -1}), InputError);
}

// The top cap of a sphere made UNSEEN, as a scan with a hole there.
volume::Volume sphere_with_unseen_cap(const synth::SynthOptions& o, int* cap_z0) {
  volume::Volume vol = synth::synthesize(o);
  const Dims d = vol.dims();
  *cap_z0 = d.z * 3 / 4;
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  for (int z = *cap_z0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      vol.read_line(y, z, line);
      for (Element& e : line)
        if (e.state == State::kSeen) e = Element::unseen();
      vol.write_line(y, z, line);
    }
  return vol;
}

TEST(ExtractMesh, NoneLeavesABoundaryAndNoFacesWhereUnseen) {
  const synth::SynthOptions o = full_coverage(shapes::Kind::kSphere, 0.06f);
  int cap_z0 = 0;
  const volume::Volume vol = sphere_with_unseen_cap(o, &cap_z0);
  const Mesh m = extract_mesh(vol, {.fill = Fill::kNone});
  const mesh::TopologyReport r = mesh::topology_report(m);
  EXPECT_TRUE(r.is_manifold);
  EXPECT_FALSE(r.is_closed);
  EXPECT_EQ(r.boundary_loops, 1u);
  ASSERT_TRUE(r.genus.has_value());
  EXPECT_EQ(*r.genus, 0);
  // A cube touching a voxel of the cap has a NaN corner: no vertex lies
  // above the last SEEN layer.
  const double z_max = vol.origin_m()[2] + (cap_z0 - 1) * vol.voxel_size_m();
  for (const Vec3f& p : m.positions) EXPECT_LE(p.z, z_max + 1e-5);
}

TEST(ExtractMesh, VripClosesTheUnseenCap) {
  int cap_z0 = 0;
  const volume::Volume vol = sphere_with_unseen_cap(full_coverage(shapes::Kind::kSphere, 0.06f), &cap_z0);
  expect_closed_genus(report_of(vol, Fill::kVrip), 0);
}

TEST(ExtractMesh, VripClosesAPocketSphereSeenFromFewViews) {
  synth::SynthOptions o;
  o.shape = shapes::Kind::kPocketSphere;
  o.voxel = 0.05f;
  o.views = 4;
  const volume::Volume vol = synth::synthesize(o);
  const mesh::TopologyReport none = report_of(vol, Fill::kNone);
  EXPECT_GT(none.boundary_loops, 0u);
  const mesh::TopologyReport vrip = report_of(vol, Fill::kVrip);
  EXPECT_TRUE(vrip.is_manifold);
  EXPECT_TRUE(vrip.is_closed);
}

// A torus seen from three views has large UNSEEN-EMPTY boundaries; noise
// there adds handles both ways: thin UNSEEN bridges across EMPTY (removed by
// an opening, erode then dilate: erosion deletes a bridge one voxel thick
// and dilation cannot regrow it) and thin EMPTY tunnels through UNSEEN
// (removed by a closing, dilate then erode). Either alone leaves some.
// Measured, seeds 1-3: noisy genus 4, 7, 3; "erode:1,dilate:1" 2, 1, 2;
// "dilate:1,erode:1" 2, 1, 2; both in turn 1, 1, 1 (plus at most one
// genus-0 speck).
TEST(ExtractMesh, OpeningThenClosingRemovesTheHandlesOfNoise) {
  synth::SynthOptions o;
  o.shape = shapes::Kind::kTorus;
  o.voxel = 0.05f;
  o.views = 3;
  o.noise = 0.1f;
  o.noise_band_voxels = 1;
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    o.seed = seed;
    volume::Volume vol = synth::synthesize(o);
    const mesh::TopologyReport noisy = report_of(vol, Fill::kVrip);
    ASSERT_TRUE(noisy.genus.has_value());
    EXPECT_GT(*noisy.genus, 1) << "seed " << seed;
    ops::apply_recipe(vol, ops::parse_recipe("erode:1,dilate:1,dilate:1,erode:1"));
    const mesh::TopologyReport cleaned = report_of(vol, Fill::kVrip);
    EXPECT_TRUE(cleaned.is_closed);
    ASSERT_TRUE(cleaned.genus.has_value());
    EXPECT_EQ(*cleaned.genus, 1) << "seed " << seed << ", noisy genus " << *noisy.genus;
    EXPECT_EQ(cleaned.largest_component_genus, 1);
  }
}

}  // namespace
}  // namespace holefill::extract
