#include "synth/synth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "shapes/shapes.h"

namespace holefill::synth {
namespace {

using volume::Element;
using volume::State;

std::vector<Element> dense(const volume::Volume& vol) {
  const Dims d = vol.dims();
  std::vector<Element> all(static_cast<std::size_t>(d.count()));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y)
      vol.read_line(y, z, std::span<Element>(all.data() + (std::size_t(z) * d.y + y) * d.x, d.x));
  return all;
}

struct Counts {
  std::int64_t empty = 0, unseen = 0, seen = 0;
};
Counts count(const std::vector<Element>& all) {
  Counts c;
  for (const Element& e : all) (e.state == State::kEmpty ? c.empty : (e.state == State::kUnseen ? c.unseen : c.seen))++;
  return c;
}

SynthOptions sphere_options() {
  SynthOptions o;
  o.voxel = 0.05f;  // radius 20 voxels
  o.views = 40;
  return o;
}

TEST(SynthEvenDirections, AreUnitAndSpreadOverTheSphere) {
  const std::vector<Vec3f> dirs = even_directions(50);
  ASSERT_EQ(dirs.size(), 50u);
  Vec3f sum{};
  for (const Vec3f& d : dirs) {
    EXPECT_NEAR(norm(d), 1.0f, 1e-5f);
    sum += d;
  }
  EXPECT_LT(norm(sum), 1.0f);  // balanced: no hemisphere favoured
  EXPECT_THROW(even_directions(0), InputError);
}

TEST(Synthesize, GridFitsTheShapeWithTheMargin) {
  const SynthOptions o = sphere_options();
  const volume::Volume vol = synthesize(o);
  const shapes::GridFit fit = shapes::fit_grid(synth_shape(o), o.voxel, o.margin);
  EXPECT_EQ(vol.dims(), fit.dims);
  EXPECT_DOUBLE_EQ(vol.voxel_size_m(), o.voxel);
  EXPECT_NEAR(vol.origin_m()[0], fit.origin.x, 1e-6);
}

// With full coverage: SEEN is exactly a band around the surface, EMPTY only
// outside it, UNSEEN only inside it.
TEST(Synthesize, FullCoverageGivesBandCarvedOutsideAndUnseenInside) {
  const SynthOptions o = sphere_options();
  const volume::Volume vol = synthesize(o);
  const std::vector<Element> all = dense(vol);
  const shapes::Shape shape = synth_shape(o);
  const std::vector<float> value = shapes::sample(
      shape, vol.dims(), {float(vol.origin_m()[0]), float(vol.origin_m()[1]), float(vol.origin_m()[2])}, o.voxel);
  std::int64_t band = 0, wrong = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const float d = value[i] / o.voxel;
    if (std::fabs(d) <= o.ramp_voxels) ++band;
    switch (all[i].state) {
      case State::kSeen:
        if (std::fabs(d) > o.ramp_voxels + 1e-3f) ++wrong;
        EXPECT_NEAR(all[i].distance_voxels(), d, 2e-3f);
        EXPECT_GT(all[i].weight(), 0.0f);
        EXPECT_TRUE(all[i].has_normal());
        break;
      case State::kEmpty:
        if (d <= 0) ++wrong;
        break;
      case State::kUnseen:
        if (d > 0) ++wrong;
        break;
    }
  }
  EXPECT_EQ(wrong, 0);
  const Counts c = count(all);
  EXPECT_EQ(c.seen, band);  // every band voxel is seen by some view
  const double r = 1.0 / o.voxel;
  const double inside = 4.0 / 3.0 * std::numbers::pi * std::pow(r - o.ramp_voxels, 3);
  EXPECT_NEAR(double(c.unseen), inside, 0.05 * inside);
  EXPECT_EQ(c.empty + c.unseen + c.seen, vol.dims().count());
}

TEST(Synthesize, SeenNormalsFollowTheShapeGradient) {
  const SynthOptions o = sphere_options();
  const volume::Volume vol = synthesize(o);
  const std::vector<Element> all = dense(vol);
  const Dims d = vol.dims();
  const auto origin = vol.origin_m();
  for (int z = 0; z < d.z; z += 3)
    for (int y = 0; y < d.y; y += 3)
      for (int x = 0; x < d.x; ++x) {
        const Element& e = all[(std::size_t(z) * d.y + y) * d.x + x];
        if (e.state != State::kSeen) continue;
        const Vec3f p{float(origin[0] + x * o.voxel), float(origin[1] + y * o.voxel), float(origin[2] + z * o.voxel)};
        EXPECT_GT(dot(normalized(e.normal()), normalized(p)), 0.99f);
      }
}

TEST(Synthesize, OneViewSeesLessAndLeavesTheFarSideUnseen) {
  SynthOptions o = sphere_options();
  o.views = 1;  // from +z
  const Counts one = count(dense(synthesize(o)));
  const Counts full = count(dense(synthesize(sphere_options())));
  EXPECT_LT(one.seen, full.seen * 3 / 5);
  EXPECT_GT(one.seen, full.seen / 5);
  EXPECT_LT(one.empty, full.empty);
  EXPECT_GT(one.unseen, full.unseen);
}

TEST(Synthesize, SameSeedGivesTheSameVolume) {
  SynthOptions o = sphere_options();
  o.views = 3;
  o.noise = 0.3f;
  o.seed = 7;
  EXPECT_EQ(dense(synthesize(o)), dense(synthesize(o)));
  o.threads = 1;
  const std::vector<Element> one_thread = dense(synthesize(o));
  o.threads = 2;
  EXPECT_EQ(one_thread, dense(synthesize(o)));
}

TEST(Synthesize, NoiseFlipsVoxelsAndDependsOnTheSeed) {
  SynthOptions o = sphere_options();
  o.views = 3;
  const std::vector<Element> clean = dense(synthesize(o));
  o.noise = 0.3f;
  o.seed = 1;
  const std::vector<Element> a = dense(synthesize(o));
  o.seed = 2;
  const std::vector<Element> b = dense(synthesize(o));
  EXPECT_NE(a, b);
  std::int64_t flips = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].state == State::kSeen, clean[i].state == State::kSeen);  // SEEN never flips
    flips += a[i].state != clean[i].state;
  }
  EXPECT_GT(flips, 100);
}

TEST(Synthesize, RejectsOptionsOutOfRange) {
  SynthOptions o = sphere_options();
  o.voxel = 0;
  EXPECT_THROW(synthesize(o), InputError);
  o = sphere_options();
  o.noise = 1.5f;
  EXPECT_THROW(synthesize(o), InputError);
  o = sphere_options();
  o.view_dirs = {Vec3f{0, 0, 0}};
  EXPECT_THROW(synthesize(o), InputError);
  o = sphere_options();
  o.voxel = 0.001f;  // 2000^3 voxels
  try {
    synthesize(o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("grid"), std::string::npos);
  }
}

}  // namespace
}  // namespace holefill::synth
