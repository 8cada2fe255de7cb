// The element quantisation, the scanline encoding and the Volume container.
#include <gtest/gtest.h>

#include <random>
#include <thread>

#include "volume/random_volume.h"
#include "volume/volume.h"

namespace holefill::volume {
namespace {

TEST(VolumeElement, SeenQuantisesToTheNearestStepAndClamps) {
  const Element e = Element::seen(1.5f + 0.3f / 1024, 2.0f, {0, 0, 2});
  EXPECT_EQ(e.state, State::kSeen);
  EXPECT_EQ(e.distance_q, 1536);
  EXPECT_EQ(e.weight_q, 512);
  EXPECT_EQ(e.normal_q, (std::array<std::int8_t, 3>{0, 0, 127}));
  const Element far = Element::seen(1000.0f, 1e9f, {-3, 4, 0});
  EXPECT_EQ(far.distance_q, 32767);
  EXPECT_EQ(far.weight_q, 65535);
  EXPECT_EQ(far.normal_q, (std::array<std::int8_t, 3>{-76, 102, 0}));  // (-0.6, 0.8, 0) * 127
  EXPECT_EQ(Element::seen(-1000.0f, -1.0f, {}).distance_q, -32768);
  EXPECT_EQ(Element::seen(0, -1.0f, {}).weight_q, 0);
  EXPECT_FALSE(Element::seen(0, 1, {}).has_normal());
}

TEST(VolumeElement, SeenRejectsNaN) {
  EXPECT_THROW(Element::seen(std::nanf(""), 1, {}), NumericError);
  EXPECT_THROW(Element::seen(0, std::nanf(""), {}), NumericError);
  EXPECT_THROW(Element::seen(0, 1, {std::nanf(""), 0, 0}), NumericError);
}

// A random line with runs of all kinds: long and short constant runs of
// every state, repeated SEEN elements and distinct ones.
std::vector<Element> random_line(std::mt19937& rng, int n) {
  std::vector<Element> line;
  while (static_cast<int>(line.size()) < n) {
    const int kind = static_cast<int>(rng() % 5);
    const int len = static_cast<int>(rng() % (rng() % 2 ? 4 : 300)) + 1;
    const Element seen = test::random_seen(rng, {1, 2, 3});
    for (int i = 0; i < len && static_cast<int>(line.size()) < n; ++i) {
      switch (kind) {
        case 0: line.push_back(Element::empty()); break;
        case 1: line.push_back(Element::unseen()); break;
        case 2: line.push_back(seen); break;
        default: line.push_back(test::random_seen(rng, {0.1f * i, 1, 0})); break;
      }
    }
  }
  return line;
}

TEST(VolumeEncodedLine, RandomLinesRoundTripExactly) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 500; ++trial) {
    const int n = trial < 70 ? trial + 1 : static_cast<int>(rng() % 3000) + 1;
    const std::vector<Element> line = random_line(rng, n);
    const EncodedLine encoded = EncodedLine::encode(line);
    ASSERT_EQ(encoded.voxel_count(), n);
    std::vector<Element> back(static_cast<std::size_t>(n));
    encoded.decode(back);
    ASSERT_EQ(back, line) << "trial " << trial;
    std::vector<State> states(static_cast<std::size_t>(n));
    encoded.decode_states(states);
    std::uint8_t mask = 0;
    for (int i = 0; i < n; ++i) {
      ASSERT_EQ(states[i], line[i].state);
      mask |= state_bit(line[i].state);
    }
    ASSERT_EQ(encoded.state_mask(), mask);
    ASSERT_EQ(EncodedLine::encode(back), encoded);  // canonical
  }
}

// side_runs against the side of each decoded voxel: maximal runs, in order,
// appended after what the vector held.
TEST(VolumeEncodedLine, SideRunsMatchTheDecodedVoxels) {
  std::mt19937 rng(11);
  auto side_of = [](const Element& e) {
    switch (e.state) {
      case State::kEmpty: return Side::kEmpty;
      case State::kUnseen: return Side::kUnseen;
      case State::kSeen: break;
    }
    return e.distance_q > 0 ? Side::kFront : Side::kBehind;
  };
  for (int trial = 0; trial < 300; ++trial) {
    const int n = static_cast<int>(rng() % 2000) + 1;
    std::vector<Element> line = random_line(rng, n);
    for (Element& e : line)  // distances of both signs, and exactly 0
      if (e.state == State::kSeen && rng() % 3 == 0) e.distance_q = static_cast<std::int16_t>(rng() % 3) - 1;
    std::vector<SideRun> runs{{-1, Side::kFront}};  // kept: runs are appended
    EncodedLine::encode(line).side_runs(runs);
    ASSERT_EQ(runs.front().begin, -1);
    std::vector<SideRun> expected{{-1, Side::kFront}};
    for (int x = 0; x < n; ++x)
      if (x == 0 || side_of(line[x]) != side_of(line[x - 1])) expected.push_back({x, side_of(line[x])});
    ASSERT_EQ(runs.size(), expected.size()) << "trial " << trial;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      ASSERT_EQ(runs[i].begin, expected[i].begin) << "trial " << trial << " run " << i;
      ASSERT_EQ(runs[i].side, expected[i].side) << "trial " << trial << " run " << i;
    }
  }
}

TEST(VolumeEncodedLine, ConstantRunCostsAFewBytesWhateverItsLength) {
  for (int n : {1, 63, 64, 65, 1000, kMaxDimension}) {
    const std::vector<Element> line(static_cast<std::size_t>(n), Element::unseen());
    const EncodedLine encoded = EncodedLine::encode(line);
    EXPECT_LE(encoded.bytes().size(), 4u) << n;
    Element value = Element::empty();
    EXPECT_TRUE(encoded.is_constant(&value));
    EXPECT_EQ(value, Element::unseen());
    EXPECT_EQ(encoded.run_count(), 1);
    EXPECT_EQ(encoded.memory_bytes(), sizeof(EncodedLine));  // held inline
  }
}

TEST(VolumeEncodedLine, SeenVoxelCostsAtMostEightBytes) {
  std::mt19937 rng(3);
  std::vector<Element> distinct, alternating;
  for (int i = 0; i < 5000; ++i) {
    distinct.push_back(Element::seen(i * 0.001f, 1.0f, {1, 0, 0}));
    alternating.push_back(i % 2 ? Element::empty() : Element::seen(i * 0.001f, 1.0f, {0, 1, 0}));
  }
  EXPECT_LE(EncodedLine::encode(distinct).bytes().size(), 8u * 5000);
  // Each SEEN voxel here is a varying run of one (1 + 7 bytes) between
  // one-byte EMPTY runs.
  EXPECT_LE(EncodedLine::encode(alternating).bytes().size(), 8u * 2500 + 2500);
}

TEST(VolumeEncodedLine, EncodeRejectsAnInvalidStateNamingTheVoxel) {
  std::vector<Element> line(10, Element::empty());
  line[6].state = static_cast<State>(5);
  try {
    (void)EncodedLine::encode(line);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("x=6"), std::string::npos) << e.what();
  }
}

TEST(VolumeEncodedLine, EmptyAndUnseenAreStoredCanonically) {
  Element odd = Element::empty();
  odd.distance_q = 5;
  odd.normal_q = {1, 2, 3};
  std::vector<Element> line(3, odd);
  std::vector<Element> back(3);
  EncodedLine::encode(line).decode(back);
  EXPECT_EQ(back, std::vector<Element>(3, Element::empty()));
}

TEST(Volume, ConstructorFillsEveryVoxel) {
  const Element fill = Element::seen(0.5f, 3.0f, {0, 1, 0});
  const Volume vol({5, 4, 3}, 0.002, {1, 2, 3}, fill);
  EXPECT_EQ(vol.dims(), (Dims{5, 4, 3}));
  EXPECT_EQ(vol.voxel_size_m(), 0.002);
  EXPECT_EQ(vol.origin_m(), (std::array<double, 3>{1, 2, 3}));
  for (const Element& e : test::dense_elements(vol)) ASSERT_EQ(e, fill);
  Element value;
  EXPECT_TRUE(vol.line_is_constant(3, 2, &value));
  EXPECT_EQ(value, fill);
}

TEST(Volume, ConstructorRejectsBadDimsAndVoxelSize) {
  EXPECT_THROW(Volume({0, 4, 4}, 0.001, {0, 0, 0}), InputError);
  EXPECT_THROW(Volume({4, kMaxDimension + 1, 4}, 0.001, {0, 0, 0}), InputError);
  EXPECT_THROW(Volume({4, 4, 4}, 0.0, {0, 0, 0}), InputError);
  EXPECT_THROW(Volume({4, 4, 4}, 0.001, {0, std::nan(""), 0}), InputError);
}

TEST(Volume, WrittenLinesReadBackAndOthersAreUntouched) {
  Volume vol({40, 3, 2}, 0.001, {0, 0, 0}, Element::empty());
  std::mt19937 rng(11);
  std::vector<Element> line = random_line(rng, 40);
  line[0] = Element::unseen();
  line[1] = Element::seen(1, 1, {});
  vol.write_line(1, 1, line);
  std::vector<Element> back(40);
  vol.read_line(1, 1, back);
  EXPECT_EQ(back, line);
  vol.read_line(2, 1, back);
  EXPECT_EQ(back, std::vector<Element>(40, Element::empty()));
  EXPECT_FALSE(vol.line_is_constant(1, 1, nullptr));
}

TEST(Volume, LineAccessOutsideTheVolumeOrWithShortSpanIsAnInputError) {
  Volume vol({8, 3, 2}, 0.001, {0, 0, 0});
  std::vector<Element> line(8), short_line(7);
  EXPECT_THROW(vol.read_line(3, 0, line), InputError);
  EXPECT_THROW(vol.read_line(0, -1, line), InputError);
  EXPECT_THROW(vol.write_line(0, 2, line), InputError);
  EXPECT_THROW(vol.read_line(0, 0, short_line), InputError);
  EXPECT_THROW(vol.write_line(0, 0, short_line), InputError);
}

TEST(Volume, ExchangeLineSwapsAndChecksTheLength) {
  Volume vol({8, 3, 2}, 0.001, {0, 0, 0}, Element::empty());
  EncodedLine line = EncodedLine::encode(std::vector<Element>(8, Element::unseen()));
  vol.exchange_line(1, 1, line);
  EXPECT_EQ(line, EncodedLine::encode(std::vector<Element>(8, Element::empty())));
  Element value;
  ASSERT_TRUE(vol.line_is_constant(1, 1, &value));
  EXPECT_EQ(value, Element::unseen());
  EncodedLine wrong = EncodedLine::encode(std::vector<Element>(9, Element::unseen()));
  EXPECT_THROW(vol.exchange_line(0, 0, wrong), InputError);
}

TEST(Volume, ConcurrentWritesOfDifferentLinesAreSafe) {
  Volume vol({300, 64, 8}, 0.001, {0, 0, 0}, Element::empty());
  std::vector<std::vector<Element>> expected(64 * 8);
  std::mt19937 rng(5);
  for (auto& line : expected) line = random_line(rng, 300);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      std::vector<Element> back(300);
      for (int z = 0; z < 8; ++z)
        for (int y = t; y < 64; y += 4) {
          vol.write_line(y, z, expected[z * 64 + y]);
          vol.read_line(y, z, back);
          if (back != expected[z * 64 + y]) std::abort();
        }
    });
  for (auto& t : threads) t.join();
  std::vector<Element> back(300);
  for (int z = 0; z < 8; ++z)
    for (int y = 0; y < 64; ++y) {
      vol.read_line(y, z, back);
      ASSERT_EQ(back, expected[z * 64 + y]);
    }
}

TEST(Volume, ConstantVolumeHoldsNoMoreThanItsLineIndex) {
  const Volume vol({256, 256, 256}, 0.001, {0, 0, 0}, Element::empty());
  const std::size_t lines = 256 * 256;
  EXPECT_GE(vol.memory_bytes(), lines * sizeof(EncodedLine));
  EXPECT_LE(vol.memory_bytes(), lines * sizeof(EncodedLine) + 1024);
}

TEST(Volume, MemoryBytesCountsHeapBuffers) {
  Volume vol({100, 2, 2}, 0.001, {0, 0, 0}, Element::empty());
  const std::size_t before = vol.memory_bytes();
  std::vector<Element> line(100);
  for (int i = 0; i < 100; ++i) line[i] = Element::seen(i * 0.01f, 1, {1, 0, 0});
  vol.write_line(0, 0, line);
  EXPECT_EQ(vol.memory_bytes(), before + vol.encoded_line(0, 0).bytes().size());
  EXPECT_GE(vol.memory_bytes(), before + 700);
}

TEST(VolumeStats, CountsStatesAndRunsOfARandomVolume) {
  const Volume vol = test::random_volume({37, 29, 23}, 17);
  std::int64_t counts[3] = {0, 0, 0};
  for (const Element& e : test::dense_elements(vol)) ++counts[static_cast<int>(e.state)];
  std::int64_t runs = 0;
  for (int z = 0; z < 23; ++z)
    for (int y = 0; y < 29; ++y) runs += vol.encoded_line(y, z).run_count();
  const VolumeStats stats = volume_stats(vol);
  EXPECT_EQ(stats.empty, counts[0]);
  EXPECT_EQ(stats.unseen, counts[1]);
  EXPECT_EQ(stats.seen, counts[2]);
  EXPECT_GT(counts[0] * counts[1] * counts[2], 0);
  EXPECT_EQ(stats.runs, runs);
  EXPECT_EQ(stats.memory_bytes, vol.memory_bytes());
}

// Pasting parts of random volumes into another, at random places, against
// the dense reference: every voxel the part covers is the part's, every
// other the old one's, and the lines stay canonical (equal to encoding the
// dense voxels).
TEST(VolumePaste, EveryVoxelIsThePartsInsideItAndTheOldOneOutside) {
  std::mt19937 rng(41);
  const Dims d{37, 29, 23};
  Volume into = test::random_volume(d, 5);
  std::vector<Element> expected = test::dense_elements(into);
  for (int trial = 0; trial < 12; ++trial) {
    std::uniform_int_distribution<int> px(1, d.x), py(1, d.y), pz(1, d.z);
    const Dims p{trial % 3 == 0 ? d.x : px(rng), py(rng), pz(rng)};  // some as wide as the volume
    const Volume part = test::random_volume(p, 100 + static_cast<std::uint32_t>(trial));
    const std::array<int, 3> at{std::uniform_int_distribution<int>(0, d.x - p.x)(rng),
                                std::uniform_int_distribution<int>(0, d.y - p.y)(rng),
                                std::uniform_int_distribution<int>(0, d.z - p.z)(rng)};
    paste(into, part, at);
    const std::vector<Element> part_voxels = test::dense_elements(part);
    for (int z = 0; z < p.z; ++z)
      for (int y = 0; y < p.y; ++y)
        for (int x = 0; x < p.x; ++x)
          expected[static_cast<std::size_t>(x + at[0] + d.x * (y + at[1] + d.y * (z + at[2])))] =
              part_voxels[static_cast<std::size_t>(x + p.x * (y + p.y * z))];
    ASSERT_EQ(test::dense_elements(into), expected) << "trial " << trial;
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y) {
        const std::span<const Element> line(expected.data() + static_cast<std::size_t>(d.x) * (y + d.y * z),
                                            static_cast<std::size_t>(d.x));
        ASSERT_TRUE(into.encoded_line(y, z) == EncodedLine::encode(line)) << "trial " << trial << " line " << y;
      }
  }
  EXPECT_THROW(paste(into, test::random_volume({5, 5, 5}, 1), {d.x - 4, 0, 0}), InputError);
  EXPECT_THROW(paste(into, Volume({2, 2, 2}, 0.5, {0, 0, 0}), {0, 0, 0}), InputError);
}

}  // namespace
}  // namespace holefill::volume
