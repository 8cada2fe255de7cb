// The operators against plain dense implementations of the thesis's
// pseudo-code, the thesis's worked examples, and the scanline cache's
// counters.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "ops/ops.h"
#include "volume/random_volume.h"

namespace holefill::ops {
namespace {

using volume::Element;
using volume::State;
using volume::Volume;

// ------------------------------------------------ dense reference operators

struct Dense {
  Dims d;
  std::vector<Element> v;
  const Element& at(int x, int y, int z) const { return v[(static_cast<std::size_t>(z) * d.y + y) * d.x + x]; }
  Element& at(int x, int y, int z) { return v[(static_cast<std::size_t>(z) * d.y + y) * d.x + x]; }
};

bool in_any(State s, std::initializer_list<State> set) {
  for (State t : set)
    if (s == t) return true;
  return false;
}

// One sweep, written as the thesis writes it: a buffer copy, a loop over the
// voxels that may change (inside the box, off the border), the rule, and the
// buffer replaces the volume.
Dense reference_sweep(const Dense& old, Operator op, Box box, float tolerance_deg) {
  const Dims d = old.d;
  Dense buffer = old;
  const Box region = intersect(box, Box{1, d.x - 2, 1, d.y - 2, 1, d.z - 2});
  auto changeable = [&](int x, int y, int z) { return region.contains(x, y, z); };
  if (op == Operator::kExpand) {
    const auto limit = static_cast<float>(std::sin(static_cast<double>(tolerance_deg) * std::numbers::pi / 180.0));
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y)
        for (int x = 0; x < d.x; ++x) {
          const Element& s = old.at(x, y, z);
          if (s.state != State::kSeen || !s.has_normal()) continue;
          const Vec3f n = normalized(s.normal());
          for (int zm = -1; zm <= 1; ++zm)
            for (int ym = -1; ym <= 1; ++ym)
              for (int xm = -1; xm <= 1; ++xm) {
                const int tx = x + xm, ty = y + ym, tz = z + zm;
                if (!changeable(tx, ty, tz)) continue;
                if (old.at(tx, ty, tz).state == State::kSeen) continue;
                const Vec3f dir =
                    normalized(Vec3f{static_cast<float>(xm), static_cast<float>(ym), static_cast<float>(zm)});
                const float dp = dot(dir, n);
                if (-limit < dp && dp < limit) buffer.at(tx, ty, tz) = s;
              }
        }
    return buffer;
  }
  std::initializer_list<State> from, trigger;
  Element to;
  const std::initializer_list<State> kE = {State::kEmpty}, kU = {State::kUnseen}, kUS = {State::kUnseen, State::kSeen};
  switch (op) {
    case Operator::kErode: from = kU, trigger = kE, to = Element::empty(); break;
    case Operator::kDilate: from = kE, trigger = kU, to = Element::unseen(); break;
    case Operator::kErodeAll: from = kUS, trigger = kE, to = Element::empty(); break;
    default: from = kE, trigger = kUS, to = Element::unseen(); break;
  }
  for (int z = 1; z < d.z - 1; ++z)
    for (int y = 1; y < d.y - 1; ++y)
      for (int x = 1; x < d.x - 1; ++x) {
        if (!changeable(x, y, z) || !in_any(old.at(x, y, z).state, from)) continue;
        const bool adjacent =
            in_any(old.at(x - 1, y, z).state, trigger) || in_any(old.at(x + 1, y, z).state, trigger) ||
            in_any(old.at(x, y - 1, z).state, trigger) || in_any(old.at(x, y + 1, z).state, trigger) ||
            in_any(old.at(x, y, z - 1).state, trigger) || in_any(old.at(x, y, z + 1).state, trigger);
        if (adjacent) buffer.at(x, y, z) = to;
      }
  return buffer;
}

Dense dense_of(const Volume& vol) { return {vol.dims(), test::dense_elements(vol)}; }

std::int64_t count_differences(const Dense& a, const Dense& b) {
  std::int64_t n = 0;
  for (std::size_t i = 0; i < a.v.size(); ++i) n += !(a.v[i] == b.v[i]);
  return n;
}

Box random_box(std::mt19937& rng, Dims d, int kind) {
  auto range = [&](int n, int& lo, int& hi) {
    lo = static_cast<int>(rng() % n) - 2;  // may start outside, at or on the border
    hi = lo + static_cast<int>(rng() % (n + 2));
  };
  Box b;
  switch (kind % 4) {
    case 0: return Box::of(d);
    case 1: return {-5, d.x + 5, -1, d.y, 0, d.z - 1};  // beyond every border
    case 2: {
      const int x = static_cast<int>(rng() % d.x), y = static_cast<int>(rng() % d.y), z = static_cast<int>(rng() % d.z);
      return {x, x + 1, y, y, z, z + 2};
    }
    default:
      range(d.x, b.x0, b.x1);
      range(d.y, b.y0, b.y1);
      range(d.z, b.z0, b.z1);
      return b;
  }
}

class OperatorMatchesDense : public ::testing::TestWithParam<Operator> {};

TEST_P(OperatorMatchesDense, OnRandomVolumesWithBoxesAndThreads) {
  const Operator op = GetParam();
  std::mt19937 rng(1234 + static_cast<int>(op));
  std::int64_t total_changed = 0;
  for (int trial = 0; trial < 16; ++trial) {
    const Dims d = trial == 0 ? Dims{64, 64, 64}
                              : Dims{3 + static_cast<int>(rng() % 62), 3 + static_cast<int>(rng() % 40),
                                     3 + static_cast<int>(rng() % 30)};
    const Volume start = test::random_volume(d, 100 + trial, trial % 3 == 0 ? 0.1 : 0.02);
    const Box box = random_box(rng, d, trial);
    const float tolerance = trial % 4 == 3 ? 45.0f : (trial % 4 == 2 ? 90.0f : 22.5f);
    const Dense expected = reference_sweep(dense_of(start), op, box, tolerance);
    for (int threads : {1, 2}) {
      Volume vol = start;
      const SweepResult r = sweep(vol, op, {.box = box, .expand_tolerance_deg = tolerance, .threads = threads});
      const Dense got = dense_of(vol);
      ASSERT_EQ(count_differences(got, expected), 0)
          << operator_name(op) << " trial " << trial << " threads " << threads;
      ASSERT_EQ(r.voxels_changed, count_differences(dense_of(start), expected));
      if (threads == 1) total_changed += r.voxels_changed;
    }
    // A second sweep from the result, whole volume, all cores.
    Volume vol = start;
    sweep(vol, op, {.box = box, .expand_tolerance_deg = tolerance});
    sweep(vol, op, {.expand_tolerance_deg = tolerance});
    const Dense twice = reference_sweep(expected, op, Box::of(d), tolerance);
    ASSERT_EQ(count_differences(dense_of(vol), twice), 0) << "second sweep, trial " << trial;
  }
  EXPECT_GT(total_changed, 1000);  // the comparison is not vacuous
}

INSTANTIATE_TEST_SUITE_P(OpsAllOperators, OperatorMatchesDense,
                         ::testing::Values(Operator::kErode, Operator::kDilate, Operator::kExpand, Operator::kErodeAll,
                                           Operator::kDilateAll),
                         [](const auto& info) {
                           std::string name(operator_name(info.param));
                           std::erase(name, '-');
                           return name;
                         });

// ------------------------------------------------------ the thesis examples

State state_at(const Volume& vol, int x, int y, int z) {
  std::vector<Element> line(static_cast<std::size_t>(vol.dims().x));
  vol.read_line(y, z, line);
  return line[static_cast<std::size_t>(x)].state;
}

TEST(OpsDilate, OneSweepMovesTheBoundaryOneVoxelAsInTheThesis) {
  // Three UNSEEN then three EMPTY voxels along x, inside a line whose
  // neighbour lines are SEEN (neither state), so only the line matters.
  Volume vol({9, 3, 3}, 0.001, {0, 0, 0}, Element::seen(0, 1, {}));
  std::vector<Element> line(9, Element::seen(0, 1, {}));
  for (int x = 1; x <= 3; ++x) line[x] = Element::unseen();
  for (int x = 4; x <= 6; ++x) line[x] = Element::empty();
  vol.write_line(1, 1, line);
  const SweepResult r = sweep(vol, Operator::kDilate);
  EXPECT_EQ(r.voxels_changed, 1);
  for (int x = 1; x <= 4; ++x) EXPECT_EQ(state_at(vol, x, 1, 1), State::kUnseen) << x;
  for (int x = 5; x <= 6; ++x) EXPECT_EQ(state_at(vol, x, 1, 1), State::kEmpty) << x;
}

TEST(OpsErodeThenDilate, RemovesAFloatingNoiseVoxel) {
  Volume vol({24, 24, 24}, 0.001, {0, 0, 0}, Element::empty());
  std::vector<Element> line(24, Element::empty());
  for (int x = 2; x <= 12; ++x) line[x] = Element::unseen();
  for (int z = 2; z <= 12; ++z)
    for (int y = 2; y <= 12; ++y) vol.write_line(y, z, line);  // the main body
  std::fill(line.begin(), line.end(), Element::empty());
  line[18] = Element::unseen();
  vol.write_line(18, 18, line);  // the noise voxel
  apply_recipe(vol, parse_recipe("erode,dilate"));
  EXPECT_EQ(state_at(vol, 18, 18, 18), State::kEmpty);
  EXPECT_EQ(volume::volume_stats(vol).unseen, 9 * 9 * 9 + 6 * 9 * 9);  // the body: core plus its faces
  EXPECT_EQ(state_at(vol, 7, 7, 7), State::kUnseen);
}

TEST(OpsDilateThenErode, ClosesAOneVoxelTunnel) {
  Volume vol({20, 20, 20}, 0.001, {0, 0, 0}, Element::empty());
  std::vector<Element> line(20, Element::empty());
  for (int x = 4; x <= 15; ++x) line[x] = Element::unseen();
  for (int z = 4; z <= 15; ++z)
    for (int y = 4; y <= 15; ++y) vol.write_line(y, z, line);
  vol.write_line(10, 10, std::vector<Element>(20, Element::empty()));  // the tunnel, open at both ends
  apply_recipe(vol, parse_recipe("dilate,erode"));
  // The tunnel is closed; only a one-voxel dent stays at each mouth (the
  // voxels in front of the mouths have no UNSEEN 6-neighbour to dilate from).
  for (int x = 5; x <= 14; ++x) EXPECT_EQ(state_at(vol, x, 10, 10), State::kUnseen) << x;
  EXPECT_EQ(state_at(vol, 4, 10, 10), State::kEmpty);
  EXPECT_EQ(state_at(vol, 15, 10, 10), State::kEmpty);
}

TEST(OpsExpand, CopiesTheWholeElementOfTheLastQualifyingSeenVoxel) {
  // Two SEEN voxels with normal +z on either side of an EMPTY voxel along x:
  // both see it at 90 degrees; the later in scan order (x = 6) wins.
  Volume vol({9, 3, 3}, 0.001, {0, 0, 0}, Element::empty());
  std::vector<Element> line(9, Element::empty());
  line[4] = Element::seen(0.25f, 2.0f, {0, 0, 1});
  line[6] = Element::seen(-0.5f, 3.0f, {0, 0, 1});
  vol.write_line(1, 1, line);
  sweep(vol, Operator::kExpand);
  vol.read_line(1, 1, line);
  EXPECT_EQ(line[5], Element::seen(-0.5f, 3.0f, {0, 0, 1}));
  EXPECT_EQ(line[3], Element::seen(0.25f, 2.0f, {0, 0, 1}));
  EXPECT_EQ(line[7], Element::seen(-0.5f, 3.0f, {0, 0, 1}));
  // Along the normal (z) nothing grows: 90 degrees away from perpendicular.
  EXPECT_EQ(state_at(vol, 4, 1, 0), State::kEmpty);
  EXPECT_EQ(state_at(vol, 4, 1, 2), State::kEmpty);
}

// -------------------------------------------------------- cache and sweeps

TEST(OpsSweep, ConstantVolumeSkipsEveryLineAndDecodesNothing) {
  Volume vol({50, 40, 30}, 0.001, {0, 0, 0}, Element::unseen());
  for (Operator op :
       {Operator::kErode, Operator::kDilate, Operator::kExpand, Operator::kErodeAll, Operator::kDilateAll}) {
    const SweepResult r = sweep(vol, op);
    EXPECT_EQ(r.lines_visited, 38 * 28);
    EXPECT_EQ(r.lines_skipped, r.lines_visited) << operator_name(op);
    EXPECT_EQ(r.lines_decoded, 0);
    EXPECT_EQ(r.lines_encoded, 0);
  }
}

TEST(OpsSweep, SweepThatChangesNothingEncodesNoLine) {
  Volume vol = test::random_volume({40, 30, 20}, 5, 0.0);
  while (sweep(vol, Operator::kErode).voxels_changed > 0) {
  }
  const std::vector<Element> before = test::dense_elements(vol);
  const SweepResult r = sweep(vol, Operator::kErode);
  EXPECT_EQ(r.voxels_changed, 0);
  EXPECT_EQ(r.lines_encoded, 0);
  EXPECT_GT(r.lines_decoded, 0);  // lines were looked at, not skipped
  EXPECT_EQ(test::dense_elements(vol), before);
}

TEST(OpsSweep, EachLineIsDecodedAtMostThreeTimesPlusItsWriteCopy) {
  // Every line holds SEEN and EMPTY voxels, so no line is skipped and an
  // expand without shifting would decode nine lines per centre.
  const Dims d{30, 20, 16};
  Volume vol(d, 0.001, {0, 0, 0}, Element::empty());
  std::mt19937 rng(2);
  std::vector<Element> line(30, Element::empty());
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      std::fill(line.begin(), line.end(), Element::empty());
      line[rng() % 30] = Element::seen(0, 1, {0, 0, 1});
      vol.write_line(y, z, line);
    }
  for (int threads : {1, 2}) {
    Volume v = vol;
    const SweepResult r = sweep(v, Operator::kExpand, {.threads = threads});
    EXPECT_EQ(r.lines_skipped, 0);
    EXPECT_GT(r.lines_encoded, 0);
    EXPECT_LE(r.lines_decoded, 3 * d.y * d.z + r.lines_encoded);
    EXPECT_GE(r.lines_decoded, r.lines_visited);
  }
}

TEST(OpsSweep, BoxedSweepVisitsOnlyTheBoxAndChangesNothingOutside) {
  const Volume start = test::random_volume({60, 50, 40}, 8, 0.1);
  Volume vol = start;
  const Box box{10, 20, 5, 14, 30, 39};  // z1 on the border: row 39 may not change
  const SweepResult r = sweep(vol, Operator::kDilateAll, {.box = box});
  EXPECT_EQ(r.lines_visited, 10 * 9);
  EXPECT_LE(r.lines_decoded, 3 * 12 * 11 + r.lines_encoded);
  EXPECT_GT(r.voxels_changed, 0);
  const Dense a = dense_of(start), b = dense_of(vol);
  for (int z = 0; z < 40; ++z)
    for (int y = 0; y < 50; ++y)
      for (int x = 0; x < 60; ++x)
        if (!(a.at(x, y, z) == b.at(x, y, z))) {
          ASSERT_TRUE(Box({10, 20, 5, 14, 30, 38}).contains(x, y, z));
        }
}

TEST(OpsSweep, OuterBorderNeverChanges) {
  const Volume start = test::random_volume({20, 18, 16}, 12, 0.2);
  Volume vol = start;
  apply_recipe(vol, parse_recipe("dilate-all:3,expand:2,erode-all:2"), {.expand_tolerance_deg = 90});
  const Dense a = dense_of(start), b = dense_of(vol);
  for (int z = 0; z < 16; ++z)
    for (int y = 0; y < 18; ++y)
      for (int x = 0; x < 20; ++x)
        if (x == 0 || y == 0 || z == 0 || x == 19 || y == 17 || z == 15) {
          ASSERT_EQ(a.at(x, y, z), b.at(x, y, z));
        }
}

TEST(OpsSweep, UndoRestoresTheVolumeExactly) {
  const Volume start = test::random_volume({40, 30, 20}, 31, 0.05);
  Volume vol = start;
  std::vector<UndoRecord> records;
  for (Operator op : {Operator::kDilate, Operator::kExpand, Operator::kErode}) {
    SweepResult r = sweep(vol, op, {.box = Box{5, 30, 3, 25, 2, 18}, .keep_undo = true});
    EXPECT_EQ(static_cast<std::int64_t>(r.undo.lines.size()), r.lines_encoded);
    records.push_back(std::move(r.undo));
  }
  ASSERT_NE(test::dense_elements(vol), test::dense_elements(start));
  for (auto it = records.rbegin(); it != records.rend(); ++it) undo(vol, std::move(*it));
  for (int z = 0; z < 20; ++z)
    for (int y = 0; y < 30; ++y) ASSERT_EQ(vol.encoded_line(y, z), start.encoded_line(y, z));
}

TEST(OpsSweep, RejectsBadToleranceAndThreads) {
  Volume vol({5, 5, 5}, 0.001, {0, 0, 0});
  EXPECT_THROW(sweep(vol, Operator::kExpand, {.expand_tolerance_deg = 0}), InputError);
  EXPECT_THROW(sweep(vol, Operator::kExpand, {.expand_tolerance_deg = 91}), InputError);
  EXPECT_THROW(sweep(vol, Operator::kErode, {.threads = -1}), InputError);
}

// ------------------------------------------------------------------ recipes

TEST(OpsRecipe, ParsesNamesAndCounts) {
  EXPECT_EQ(parse_recipe("erode:2,dilate:2,expand:1"),
            (std::vector<Step>{{Operator::kErode, 2}, {Operator::kDilate, 2}, {Operator::kExpand, 1}}));
  EXPECT_EQ(parse_recipe(" erode-all , dilate-all:3 "),
            (std::vector<Step>{{Operator::kErodeAll, 1}, {Operator::kDilateAll, 3}}));
  EXPECT_TRUE(parse_recipe("").empty());
  EXPECT_TRUE(parse_recipe("none").empty());
}

TEST(OpsRecipe, FormatParsesBack) {
  const std::vector<Step> steps{{Operator::kDilateAll, 4}, {Operator::kExpand, 1}};
  EXPECT_EQ(format_recipe(steps), "dilate-all:4,expand:1");
  EXPECT_EQ(parse_recipe(format_recipe(steps)), steps);
  EXPECT_EQ(format_recipe({}), "none");
}

TEST(OpsRecipe, BadTokensAreInputErrorsNamingTheToken) {
  for (const char* bad : {"erode:0", "grow", "erode:x", "erode:2,", "dilate:-1", "erode:1:2"}) {
    try {
      (void)parse_recipe(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("step '"), std::string::npos) << e.what();
    }
  }
}

TEST(OpsRecipe, ApplyEqualsTheSweepsInOrderAndReportsProgress) {
  const Volume start = test::random_volume({30, 25, 20}, 41, 0.05);
  Volume a = start, b = start;
  std::vector<double> fractions;
  const std::int64_t changed = apply_recipe(a, parse_recipe("dilate:2,erode"),
                                            {.progress = [&](std::string_view, double f) { fractions.push_back(f); }});
  std::int64_t expected = 0;
  expected += sweep(b, Operator::kDilate).voxels_changed;
  expected += sweep(b, Operator::kDilate).voxels_changed;
  expected += sweep(b, Operator::kErode).voxels_changed;
  EXPECT_EQ(changed, expected);
  EXPECT_EQ(test::dense_elements(a), test::dense_elements(b));
  EXPECT_EQ(fractions.back(), 1.0);
  EXPECT_EQ(fractions.size(), 3u);
}

}  // namespace
}  // namespace holefill::ops

namespace holefill::ops {
namespace {

// The operator table is the one list of operators: every Operator has its
// own row, found by its name, and a recipe of every name reads back.
TEST(OpsTable, EveryOperatorHasOneRowFoundByItsName) {
  constexpr int kCount = static_cast<int>(Operator::kDiffuseNormal) + 1;
  ASSERT_EQ(kOperatorTable.size(), static_cast<std::size_t>(kCount));
  std::vector<Step> all;
  for (int i = 0; i < kCount; ++i) {
    const auto op = static_cast<Operator>(i);
    EXPECT_EQ(operator_info(op).op, op) << i;
    const OperatorInfo* found = find_operator(operator_name(op));
    ASSERT_NE(found, nullptr) << operator_name(op);
    EXPECT_EQ(found->op, op);
    EXPECT_FALSE(operator_info(op).help.empty());
    EXPECT_EQ(is_diffusion(op), operator_info(op).max_count == kMaxDiffuseReach);
    all.push_back({op, 2});
  }
  EXPECT_EQ(find_operator("carve"), nullptr);
  EXPECT_EQ(parse_recipe(format_recipe(all)), all);
  EXPECT_EQ(operator_names(), "erode, dilate, expand, erode-all, dilate-all, diffuse, diffuse-normal");
}

// apply_step is the sweeps of the step, and a step its progress cancels
// leaves the volume as it was.
TEST(OpsTable, ApplyStepIsTheSweepsAndACancelledStepIsUndone) {
  const Volume start = test::random_volume({30, 25, 20}, 43, 0.05);
  Volume a = start, b = start;
  const StepResult r = apply_step(a, {Operator::kDilate, 3}, {.keep_undo = true});
  std::int64_t expected = 0;
  for (int i = 0; i < 3; ++i) expected += sweep(b, Operator::kDilate).voxels_changed;
  EXPECT_EQ(r.voxels_changed, expected);
  ASSERT_GT(expected, 0);
  EXPECT_EQ(test::dense_elements(a), test::dense_elements(b));
  undo(a, r.undo);
  EXPECT_EQ(test::dense_elements(a), test::dense_elements(start));

  Volume c = start;
  int reports = 0;
  const auto cancel_after_two = [&](std::string_view, double) {
    if (++reports == 2) throw std::runtime_error("cancelled");
  };
  EXPECT_THROW(apply_step(c, {Operator::kErode, 4}, {.progress = cancel_after_two}), std::runtime_error);
  EXPECT_EQ(reports, 2);
  EXPECT_EQ(test::dense_elements(c), test::dense_elements(start));
  EXPECT_THROW(apply_step(c, {Operator::kErode, kMaxSweeps + 1}), InputError);
  EXPECT_THROW(apply_step(c, {Operator::kDiffuse, kMaxDiffuseReach + 1}), InputError);
}

}  // namespace
}  // namespace holefill::ops
