// VRIP's .vri volumes: the mapping of value and weight on a hand-made file,
// read_volume's dispatch, and every kind of damage with its exact message.
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <string>

#include "volume/temp_dir.h"
#include "volume/volume.h"
#include "volume/vri_fixture.h"

namespace holefill::volume {
namespace {

std::vector<Element> line_of(const Volume& v, int y, int z) {
  std::vector<Element> out(static_cast<std::size_t>(v.dims().x));
  v.read_line(y, z, out);
  return out;
}

std::string error_of(const test::VriFile& f) {
  const std::vector<char> bytes = f.bytes();
  try {
    (void)parse_vri(bytes, "t.vri");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

std::string error_of_bytes(const std::vector<char>& bytes) {
  try {
    (void)parse_vri(bytes, "t.vri");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(VolumeVri, TinyFileMapsValueAndWeightToStatesDistancesAndWeights) {
  const std::vector<char> bytes = test::tiny_vri().bytes();
  const Volume v = parse_vri(bytes, "tiny.vri");
  EXPECT_EQ(v.dims(), (Dims{4, 2, 2}));
  EXPECT_EQ(v.voxel_size_m(), 0.5);
  EXPECT_EQ(v.origin_m(), (std::array<double, 3>{-0.125, 0.25, 1.5}));
  for (const Element& e : line_of(v, 0, 0)) EXPECT_EQ(e, Element::unseen());
  for (const Element& e : line_of(v, 1, 0)) EXPECT_EQ(e, Element::empty());
  // Ramp 6 voxels wide by default: value 0 is 3 voxels in front, 65535 3 behind.
  const auto seen = line_of(v, 0, 1);
  EXPECT_EQ(seen[0], Element::seen(3.0f, 1.0f, {}));
  EXPECT_EQ(seen[1], Element::seen(1.5f, 2.0f, {}));
  EXPECT_EQ(seen[2], Element::seen(-1.5f, 0.0f, {}));  // false data: SEEN of weight 0
  EXPECT_EQ(seen[3], Element::seen(-3.0f, 3.0f, {}));
  EXPECT_FLOAT_EQ(seen[0].distance_voxels(), 3.0f);
  EXPECT_FLOAT_EQ(seen[3].weight(), 3.0f);
  const auto mixed = line_of(v, 1, 1);
  EXPECT_EQ(mixed[0], Element::empty());
  EXPECT_EQ(mixed[1], Element::empty());
  EXPECT_EQ(mixed[2], Element::empty());   // weight 0, value 32767: in front
  EXPECT_EQ(mixed[3], Element::unseen());  // weight 0, value 32768
  const VolumeStats s = volume_stats(v);
  EXPECT_EQ(s.empty, 7);
  EXPECT_EQ(s.unseen, 5);
  EXPECT_EQ(s.seen, 4);
}

TEST(VolumeVri, RampWidthOptionScalesDistances) {
  const std::vector<char> bytes = test::tiny_vri().bytes();
  // 2 m wide at 0.5 m voxels: 4 voxels, value 0 is 2 voxels in front.
  const Volume v = parse_vri(bytes, "tiny.vri", {.ramp_width_m = 2.0});
  EXPECT_EQ(line_of(v, 0, 1)[0], Element::seen(2.0f, 1.0f, {}));
  EXPECT_EQ(line_of(v, 0, 1)[3], Element::seen(-2.0f, 3.0f, {}));
}

TEST(VolumeVri, NegativeRampWidthIsRefused) {
  const std::vector<char> bytes = test::tiny_vri().bytes();
  try {
    (void)parse_vri(bytes, "tiny.vri", {.ramp_width_m = -1});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "tiny.vri: ramp width -1.000000 m not finite and >= 0 (0 = the default)");
  }
}

TEST(VolumeVri, ReadVolumeDispatchesOnTheExtensionInAnyCase) {
  test::TempDir dir;
  const std::vector<char> bytes = test::tiny_vri().bytes();
  for (const char* name : {"a.vri", "b.VRI"}) {
    std::ofstream(dir / name, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    const Volume v = read_volume(dir / name);
    EXPECT_EQ(volume_stats(v).seen, 4) << name;
  }
  EXPECT_TRUE(is_vri_path("x/y.Vri"));
  EXPECT_FALSE(is_vri_path("x/y.hfv"));
}

TEST(VolumeVri, ErrorsNameTheFileAndByteOffset) {
  {
    const std::vector<char> bytes(10, 0);
    EXPECT_EQ(error_of_bytes(bytes), "t.vri: byte 0: truncated header: 10 bytes, a .vri header needs 44");
  }
  auto f = test::tiny_vri();
  f.ydim = 0;
  EXPECT_EQ(error_of(f), "t.vri: byte 4: header: ydim 0 not in [1, 65536]");
  f = test::tiny_vri();
  f.zdim = 70000;
  EXPECT_EQ(error_of(f), "t.vri: byte 8: header: zdim 70000 not in [1, 65536]");
  f = test::tiny_vri();
  f.axis = 1;
  EXPECT_EQ(error_of(f), "t.vri: byte 12: header: axis 1 not supported (only 2: scanlines along x, z outer)");
  f = test::tiny_vri();
  f.flip = 1;
  EXPECT_EQ(error_of(f), "t.vri: byte 16: header: flip 1 not supported (only 0)");
  f = test::tiny_vri();
  f.origin[1] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(error_of(f), "t.vri: byte 24: header: origin[1] not finite");
  f = test::tiny_vri();
  f.resolution = -0.5f;
  EXPECT_EQ(error_of(f), "t.vri: byte 32: header: resolution -0.500000 m not finite and positive");
  f = test::tiny_vri();
  f.ydim = 1000;
  EXPECT_EQ(error_of(f),
            "t.vri: byte 4: header: 1000 x 2 scanlines cannot fit in the 56 bytes after the header "
            "(each needs at least 8)");
  f = test::tiny_vri();
  f.run_bytes = 2;
  EXPECT_EQ(error_of(f),
            "t.vri: byte 36: header: run-code bytes 2 not in [16, 56] (two codes per scanline at least, at most "
            "the file)");
  f = test::tiny_vri();
  f.run_bytes = 24;
  EXPECT_EQ(error_of(f), "t.vri: byte 36: header: run-code bytes 24, the scanlines hold 20");
  f = test::tiny_vri();
  f.element_bytes = 8;
  EXPECT_EQ(error_of(f),
            "t.vri: byte 40: header: element bytes 8, the scanlines hold 36 (more than the header allows)");
  f = test::tiny_vri();
  f.lines[1][0].length = 5;
  EXPECT_EQ(error_of(f), "t.vri: byte 52: line y=1 z=0: run of 5 voxels at x=0 passes xdim 4");
  f = test::tiny_vri();
  f.lines[1][0].length = 3;
  EXPECT_EQ(error_of(f), "t.vri: byte 58: line y=1 z=0: run lengths add up to 3, expected xdim 4");
  {
    std::vector<char> bytes = test::tiny_vri().bytes();
    bytes.push_back(0);
    EXPECT_EQ(error_of_bytes(bytes), "t.vri: byte 100: 1 bytes after the last scanline");
  }
  {
    // One line of one varying run of 4, cut inside its elements.
    test::VriFile one;
    one.xdim = 4;
    one.ydim = one.zdim = 1;
    one.lines = {{{true, 4, {{0, 255}, {0, 255}, {0, 255}, {0, 255}}}}};
    std::vector<char> bytes = one.bytes();
    bytes.resize(54);
    EXPECT_EQ(error_of_bytes(bytes),
              "t.vri: byte 46: line y=0 z=0: truncated: the run at byte 44 needs 16 bytes of elements, the file "
              "has 8");
    // Two constant runs of 2, cut before the end code.
    one.lines = {{{false, 2, {{0, 0}}}, {false, 2, {{65535, 0}}}}};
    bytes = one.bytes();
    bytes.resize(56);
    EXPECT_EQ(error_of_bytes(bytes), "t.vri: byte 56: line y=0 z=0: truncated: no run code (the file ends)");
  }
}

// The fuzzer's seeds stay valid files (fuzz/seeds/fuzz_vri).
TEST(VolumeVri, EveryFuzzSeedParses) {
  std::size_t seeds = 0;
  for (const auto& entry : std::filesystem::directory_iterator(HOLEFILL_DATA_DIR "/../fuzz/seeds/fuzz_vri")) {
    const Volume v = read_volume(entry.path());
    EXPECT_EQ(volume_stats(v).empty + volume_stats(v).unseen + volume_stats(v).seen, v.dims().count());
    ++seeds;
  }
  EXPECT_GE(seeds, 3u);
}

TEST(VolumeVri, MissingFileIsAnIoErrorNamingIt) {
  try {
    (void)read_vri("no/such/file.vri");
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/file.vri"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace holefill::volume
