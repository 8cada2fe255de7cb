// The .hfv file: round trips and every kind of damage.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "volume/random_volume.h"
#include "volume/temp_dir.h"
#include "volume/volume.h"

namespace holefill::volume {
namespace {

std::vector<std::uint8_t> slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void spit(const std::filesystem::path& p, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// CRC-32 as docs/hfv-format.md specifies it, written bit by bit.
std::uint32_t crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0xEDB88320u : c >> 1;
  }
  return ~c;
}
// Recomputes the trailing checksum after an edit, so that the reader's
// structural checks are what fails.
void fix_checksum(std::vector<std::uint8_t>& bytes) {
  const std::uint32_t c = crc32(bytes.data(), bytes.size() - 4);
  for (int i = 0; i < 4; ++i) bytes[bytes.size() - 4 + i] = static_cast<std::uint8_t>(c >> (8 * i));
}

// Expects read_volume to throw InputError whose message holds the file name
// and each of `parts`.
void expect_input_error(const std::filesystem::path& path, std::initializer_list<std::string> parts) {
  try {
    (void)read_volume(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
    for (const std::string& part : parts) EXPECT_NE(what.find(part), std::string::npos) << what;
  }
}

void expect_same(const Volume& a, const Volume& b) {
  ASSERT_EQ(a.dims(), b.dims());
  EXPECT_EQ(a.voxel_size_m(), b.voxel_size_m());
  EXPECT_EQ(a.origin_m(), b.origin_m());
  for (int z = 0; z < a.dims().z; ++z)
    for (int y = 0; y < a.dims().y; ++y) ASSERT_EQ(a.encoded_line(y, z), b.encoded_line(y, z));
  EXPECT_EQ(test::dense_elements(a), test::dense_elements(b));
}

TEST(VolumeHfv, RandomVolumeRoundTripsExactly) {
  test::TempDir dir;
  Volume vol = test::random_volume({50, 33, 21}, 23);
  vol = Volume(vol);  // copies are exact too
  write_volume(vol, dir / "a.hfv");
  expect_same(read_volume(dir / "a.hfv"), vol);
}

TEST(VolumeHfv, VolumeWithoutNormalsRoundTripsInFourBytesPerSeenVoxel) {
  test::TempDir dir;
  Volume vol({200, 3, 3}, 0.0005, {-0.1, 0.2, 0.3}, Element::empty());
  std::vector<Element> line(200, Element::unseen());
  for (int x = 50; x < 150; ++x) line[x] = Element::seen(x * 0.01f - 1.0f, 2.0f, {});
  vol.write_line(1, 1, line);
  write_volume(vol, dir / "a.hfv");
  expect_same(read_volume(dir / "a.hfv"), vol);
  // 72 bytes of header and checksum, 9 lines of a length byte and one or a
  // few runs; 100 SEEN voxels of 4 bytes.
  EXPECT_LE(std::filesystem::file_size(dir / "a.hfv"), 72u + 9 * 4 + 4 * 100 + 8);
}

TEST(VolumeHfv, ForeignFileIsAnInputErrorSayingBadMagic) {
  test::TempDir dir;
  spit(dir / "a.hfv", {'p', 'l', 'y', '\n', 'f', 'o', 'r', 'm', 'a', 't'});
  expect_input_error(dir / "a.hfv", {"bad magic"});
  spit(dir / "b.hfv", {});
  expect_input_error(dir / "b.hfv", {"bad magic"});
}

TEST(VolumeHfv, MissingFileIsAnIoError) {
  test::TempDir dir;
  EXPECT_THROW((void)read_volume(dir / "none.hfv"), IoError);
}

TEST(VolumeHfv, TruncatedFileIsAnInputErrorAtEveryLength) {
  test::TempDir dir;
  write_volume(test::random_volume({20, 10, 6}, 3), dir / "a.hfv");
  const std::vector<std::uint8_t> bytes = slurp(dir / "a.hfv");
  for (std::size_t n = 8; n < bytes.size(); n += 1 + n / 8) {
    spit(dir / "t.hfv", {bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n)});
    expect_input_error(dir / "t.hfv", {"truncated"});
  }
}

TEST(VolumeHfv, FlippedByteIsAChecksumMismatch) {
  test::TempDir dir;
  write_volume(test::random_volume({20, 10, 6}, 4), dir / "a.hfv");
  std::vector<std::uint8_t> bytes = slurp(dir / "a.hfv");
  bytes[bytes.size() / 2] ^= 0x10;
  spit(dir / "a.hfv", bytes);
  expect_input_error(dir / "a.hfv", {"checksum mismatch"});
}

// A 4x2x1 volume of constant lines: header, then per line a length byte (1)
// and one run header.
std::vector<std::uint8_t> tiny_file(const test::TempDir& dir) {
  write_volume(Volume({4, 2, 1}, 0.001, {0, 0, 0}, Element::empty()), dir / "tiny.hfv");
  std::vector<std::uint8_t> bytes = slurp(dir / "tiny.hfv");
  EXPECT_EQ(bytes.size(), 68u + 2 * 2 + 4);
  return bytes;
}

TEST(VolumeHfv, RunLengthsNotAddingUpNameTheLine) {
  test::TempDir dir;
  std::vector<std::uint8_t> bytes = tiny_file(dir);
  bytes[68 + 2 + 1] = 0x02;  // line y=1 z=0: EMPTY run of 3, not 4
  fix_checksum(bytes);
  spit(dir / "a.hfv", bytes);
  expect_input_error(dir / "a.hfv", {"line y=1 z=0", "run lengths add to 3, expected 4"});
  bytes[68 + 2 + 1] = 0x09;  // a run of 10
  fix_checksum(bytes);
  spit(dir / "a.hfv", bytes);
  expect_input_error(dir / "a.hfv", {"line y=1 z=0", "run lengths add to 10"});
}

TEST(VolumeHfv, LineLengthPastTheEndNamesTheLine) {
  test::TempDir dir;
  std::vector<std::uint8_t> bytes = tiny_file(dir);
  bytes[68 + 2] = 0x7F;
  fix_checksum(bytes);
  spit(dir / "a.hfv", bytes);
  expect_input_error(dir / "a.hfv", {"line y=1 z=0", "past the end"});
}

TEST(VolumeHfv, ElementDataPastTheLineNamesTheLine) {
  test::TempDir dir;
  std::vector<std::uint8_t> bytes = tiny_file(dir);
  bytes[68 + 1] = 0xC3;  // line y=0 z=0: varying SEEN run of 4, no data
  fix_checksum(bytes);
  spit(dir / "a.hfv", bytes);
  expect_input_error(dir / "a.hfv", {"line y=0 z=0", "element data"});
}

TEST(VolumeHfv, HugeDimsAreRejectedBeforeAllocating) {
  test::TempDir dir;
  std::vector<std::uint8_t> bytes = tiny_file(dir);
  bytes[20] = 0xFF;  // dims.y = 0xFFFF... (negative)
  bytes[21] = 0xFF;
  bytes[22] = 0xFF;
  bytes[23] = 0x7F;
  fix_checksum(bytes);
  spit(dir / "a.hfv", bytes);
  expect_input_error(dir / "a.hfv", {"dims[1]"});
  bytes[20] = 0x00;  // dims.y = 65536: allowed, but 65536 lines cannot fit
  bytes[21] = 0x00;
  bytes[22] = 0x01;
  bytes[23] = 0x00;
  fix_checksum(bytes);
  spit(dir / "a.hfv", bytes);
  expect_input_error(dir / "a.hfv", {"truncated", "scanlines"});
}

TEST(VolumeHfv, UnknownVersionAndLayoutAreInputErrors) {
  test::TempDir dir;
  std::vector<std::uint8_t> bytes = tiny_file(dir);
  bytes[8] = 9;
  fix_checksum(bytes);
  spit(dir / "a.hfv", bytes);
  expect_input_error(dir / "a.hfv", {"version 9"});
  bytes[8] = 1;
  bytes[12] = 0x40;
  fix_checksum(bytes);
  spit(dir / "a.hfv", bytes);
  expect_input_error(dir / "a.hfv", {"element layout"});
}

// A mask of `d`: UNSEEN where (x + 2y + 3z) % period == 0.
Volume striped_mask(Dims d, int period) {
  Volume m(d, 0.001, {0, 0, 0}, Element::empty());
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      for (int x = 0; x < d.x; ++x) line[x] = (x + 2 * y + 3 * z) % period == 0 ? Element::unseen() : Element::empty();
      m.write_line(y, z, line);
    }
  return m;
}

void expect_same_evidence(const Evidence& a, const Evidence& b) {
  ASSERT_EQ(a.weak.has_value(), b.weak.has_value());
  ASSERT_EQ(a.unseen_before_fill.has_value(), b.unseen_before_fill.has_value());
  if (a.weak) expect_same(*a.weak, *b.weak);
  if (a.unseen_before_fill) expect_same(*a.unseen_before_fill, *b.unseen_before_fill);
  EXPECT_EQ(a.scan_disagreement_m, b.scan_disagreement_m);
  EXPECT_EQ(a.scan_spacing_m, b.scan_spacing_m);
}

TEST(VolumeHfv, EvidenceRoundTripsExactlyInVersionTwo) {
  test::TempDir dir;
  Volume vol = test::random_volume({50, 33, 21}, 29);
  const Dims d = vol.dims();
  auto with_origin = [&](const Volume& m) {  // masks share the volume's grid
    Volume out(d, vol.voxel_size_m(), vol.origin_m(), Element::empty());
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y) {
        EncodedLine line = m.encoded_line(y, z);
        out.exchange_line(y, z, line);
      }
    return out;
  };
  for (int masks = 0; masks < 4; ++masks) {
    Evidence e{.scan_disagreement_m = 9.6e-5, .scan_spacing_m = 7.5e-4};
    if (masks & 1) e.weak = with_origin(striped_mask(d, 7));
    if (masks & 2) e.unseen_before_fill = with_origin(striped_mask(d, 3));
    Volume v = vol;
    v.set_evidence(e);
    write_volume(v, dir / "e.hfv");
    EXPECT_EQ(slurp(dir / "e.hfv")[8], 2) << masks;
    const Volume back = read_volume(dir / "e.hfv");
    expect_same(back, v);
    expect_same_evidence(back.evidence(), v.evidence());
  }
}

TEST(VolumeHfv, VolumeWithoutEvidenceIsVersionOneAndReadsWithNone) {
  test::TempDir dir;
  const Volume vol = test::random_volume({20, 10, 6}, 5);
  write_volume(vol, dir / "a.hfv");
  EXPECT_EQ(slurp(dir / "a.hfv")[8], 1);  // readable by older holefill
  EXPECT_TRUE(read_volume(dir / "a.hfv").evidence().empty());
}

// tiny_file's volume with a weak-evidence mask of its grid: 68 bytes of
// header, 4 of scanlines, the mask count at 72, disagreement at 76, spacing
// at 84, the mask's kind at 92, its size at 96 and its two lines at 104.
std::vector<std::uint8_t> tiny_file_with_mask(const test::TempDir& dir) {
  Volume v({4, 2, 1}, 0.001, {0, 0, 0}, Element::empty());
  v.set_evidence({.weak = Volume({4, 2, 1}, 0.001, {0, 0, 0}, Element::empty()), .scan_disagreement_m = 1e-4});
  write_volume(v, dir / "tiny2.hfv");
  std::vector<std::uint8_t> bytes = slurp(dir / "tiny2.hfv");
  EXPECT_EQ(bytes.size(), 68u + 4 + 20 + 12 + 4 + 4);
  return bytes;
}

TEST(VolumeHfv, DamagedEvidenceIsAnInputErrorNamingThePlace) {
  test::TempDir dir;
  const std::vector<std::uint8_t> good = tiny_file_with_mask(dir);
  ASSERT_EQ(good[104], 1);     // the mask's first line: one byte of runs,
  ASSERT_EQ(good[105], 0x03);  // a constant EMPTY run of 4
  auto expect = [&](std::vector<std::uint8_t> bytes, std::initializer_list<std::string> parts) {
    fix_checksum(bytes);
    spit(dir / "bad.hfv", bytes);
    expect_input_error(dir / "bad.hfv", parts);
  };
  std::vector<std::uint8_t> b = good;
  b[72] = 3;
  expect(b, {"byte 72", "mask count 3"});
  b = good;
  b[92] = 7;
  expect(b, {"byte 92", "unknown mask kind 7"});
  b = good;
  b[83] = 0x7F;  // the disagreement's top byte: NaN
  b[82] = 0xF8;
  expect(b, {"scan disagreement"});
  b = good;
  b[105] = 0x83;  // a constant SEEN run
  expect(b, {"weak-evidence mask: line y=0 z=0", "a SEEN run in a mask"});
  b = good;
  b.insert(b.end() - 4, 0);
  expect(b, {"1 bytes after the last mask"});
  for (std::size_t n = 69; n < good.size(); ++n) {
    spit(dir / "t.hfv", {good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n)});
    EXPECT_THROW((void)read_volume(dir / "t.hfv"), InputError) << n;
  }
}

TEST(VolumeEvidence, MasksMustShareTheGridAndHoldNoSeenVoxel) {
  Volume v({4, 3, 2}, 0.001, {0, 0, 0});
  EXPECT_THROW(v.set_evidence({.weak = Volume({4, 3, 3}, 0.001, {0, 0, 0})}), InputError);
  EXPECT_THROW(v.set_evidence({.unseen_before_fill = Volume({4, 3, 2}, 0.001, {0, 0, 0}, Element::seen(1, 1, {}))}),
               InputError);
  EXPECT_THROW(v.set_evidence({.scan_spacing_m = -1}), InputError);
  EXPECT_TRUE(v.evidence().empty());
  v.set_evidence({.scan_spacing_m = 1e-3});
  const Volume copy = v;  // copies share it
  EXPECT_EQ(&copy.evidence(), &v.evidence());
}

TEST(VolumeEvidence, GrownGridPadsTheMasksAsNeverObserved) {
  Volume v({4, 3, 2}, 0.001, {0, 0, 0}, Element::empty());
  v.set_evidence({.weak = Volume({4, 3, 2}, 0.001, {0, 0, 0}, Element::unseen()),
                  .unseen_before_fill = Volume({4, 3, 2}, 0.001, {0, 0, 0}, Element::empty()),
                  .scan_spacing_m = 1e-3});
  const Volume g = grown_grid(v, {1, 0, 2}, {0, 1, 0});
  ASSERT_EQ(g.dims(), (Dims{5, 4, 4}));
  EXPECT_EQ(g.origin_m()[0], -0.001);
  EXPECT_EQ(g.evidence().scan_spacing_m, 1e-3);
  const VolumeStats weak = volume_stats(*g.evidence().weak), before = volume_stats(*g.evidence().unseen_before_fill);
  EXPECT_EQ(weak.unseen, 4 * 3 * 2);                // the old grid's, nothing weak added
  EXPECT_EQ(before.unseen, 5 * 4 * 4 - 4 * 3 * 2);  // the added voxels were never observed
  EXPECT_EQ(g.encoded_line(0, 2).at(1).state, State::kEmpty);
}

TEST(VolumeHfv, FailedWriteLeavesTheOldFile) {
  test::TempDir dir;
  write_volume(Volume({4, 2, 1}, 0.001, {0, 0, 0}), dir / "a.hfv");
  const auto before = slurp(dir / "a.hfv");
  EXPECT_THROW(write_volume(Volume({4, 2, 1}, 0.001, {0, 0, 0}), dir / "missing" / "a.hfv"), IoError);
  EXPECT_EQ(slurp(dir / "a.hfv"), before);
}

}  // namespace
}  // namespace holefill::volume

namespace holefill::volume {
namespace {

void put_f64_at(std::vector<std::uint8_t>& bytes, std::size_t at, double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, 8);
  for (int i = 0; i < 8; ++i) bytes[at + i] = static_cast<std::uint8_t>(u >> (8 * i));
}

TEST(VolumeHfv, VoxelSizeAndOriginOutOfRangeAreRefusedByTheReaderNamingTheFile) {
  // Values that read fine but break later (vertices at infinity, a voxel of
  // 1e-300 m) are refused where they come in, naming the file and the field.
  test::TempDir dir;
  const std::vector<std::uint8_t> good = tiny_file(dir);
  std::vector<std::uint8_t> bytes = good;
  put_f64_at(bytes, 28, 1e-300);  // voxel size
  fix_checksum(bytes);
  spit(dir / "a.hfv", bytes);
  expect_input_error(dir / "a.hfv", {"header: voxel size 1e-300 m not in"});
  bytes = good;
  put_f64_at(bytes, 36, 1e308);  // origin x
  fix_checksum(bytes);
  spit(dir / "a.hfv", bytes);
  expect_input_error(dir / "a.hfv", {"header: origin[0] = 1e+308 m"});
  bytes = good;
  put_f64_at(bytes, 52, -300.0);  // origin z: 300 m away, 300000 voxels of 1 mm
  fix_checksum(bytes);
  spit(dir / "a.hfv", bytes);
  expect_input_error(dir / "a.hfv", {"header: origin[2]", "single-precision"});
}

TEST(VolumeHfv, ReadingCostsTheRunsNotTheDeclaredVoxels) {
  // 65536 x 512 x 256 = 8.6 G voxels of EMPTY, in 131072 one-run lines: a
  // few hundred kB of file. Expanding every line to voxels would take
  // minutes; reading runs takes well under a second.
  test::TempDir dir;
  const Dims dims{kMaxDimension, 512, 256};
  write_volume(Volume(dims, 0.001, {0, 0, 0}, Element::empty()), dir / "huge.hfv");
  EXPECT_LT(std::filesystem::file_size(dir / "huge.hfv"), 1'000'000u);
  const Volume vol = read_volume(dir / "huge.hfv");
  const VolumeStats stats = volume_stats(vol);
  EXPECT_EQ(stats.empty, dims.count());
  EXPECT_EQ(stats.runs, std::int64_t{512} * 256);
}

TEST(EncodedLineRuns, EncodingRunsEqualsEncodingTheirVoxels) {
  // Runs that join (equal neighbours, EMPTY next to EMPTY), single SEEN
  // voxels that share a varying run, and long runs, against encode() of the
  // expanded voxels.
  std::mt19937 rng(7);
  const Element seen_a = Element::seen(0.5f, 2.0f, {0, 0, 1}), seen_b = Element::seen(-1.0f, 1.0f, {1, 0, 0});
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<EncodedLine::Run> runs;
    std::vector<Element> voxels;
    const int n_runs = 1 + static_cast<int>(rng() % 12);
    for (int r = 0; r < n_runs; ++r) {
      Element e;
      switch (rng() % 5) {
        case 0: e = Element::empty(); break;
        case 1: e = Element::unseen(); break;
        case 2: e = seen_a; break;
        case 3: e = seen_b; break;
        default: e = Element::seen(static_cast<float>(rng() % 7) - 3.0f, 1.0f, {0, 1, 0}); break;
      }
      const std::uint32_t count = rng() % 4 == 0 ? 1 + rng() % 300 : 1 + rng() % 3;
      if (voxels.size() + count > static_cast<std::size_t>(kMaxDimension)) break;
      runs.push_back({e, count});
      voxels.insert(voxels.end(), count, e);
    }
    ASSERT_EQ(EncodedLine::encode(runs), EncodedLine::encode(voxels)) << "trial " << trial;
  }
  const std::vector<EncodedLine::Run> long_run = {{Element::unseen(), static_cast<std::uint32_t>(kMaxDimension)}};
  EXPECT_EQ(EncodedLine::encode(long_run).voxel_count(), kMaxDimension);
  const std::vector<EncodedLine::Run> too_long = {{Element::unseen(), static_cast<std::uint32_t>(kMaxDimension)},
                                                  {Element::empty(), 1}};
  EXPECT_THROW(EncodedLine::encode(too_long), InputError);
  const std::vector<EncodedLine::Run> zero = {{Element::empty(), 0}};
  EXPECT_THROW(EncodedLine::encode(zero), InputError);
}

TEST(GridProblem, NamesEachWayAGridIsUnfit) {
  EXPECT_EQ(grid_problem({4, 4, 4}, 0.001, {0, 0, 0}), "");
  EXPECT_EQ(grid_problem({4, 4, 4}, 0.001, {-100, 50, 200}), "");  // 200 m of 1 mm voxels: within 2^18
  EXPECT_NE(grid_problem({0, 4, 4}, 0.001, {0, 0, 0}).find("dims 0x4x4"), std::string::npos);
  EXPECT_NE(grid_problem({4, 4, 4}, 1e-9, {0, 0, 0}).find("voxel size 1e-09 m not in"), std::string::npos);
  EXPECT_NE(grid_problem({4, 4, 4}, 1e4, {0, 0, 0}).find("voxel size"), std::string::npos);
  EXPECT_NE(grid_problem({4, 4, 4}, std::nan(""), {0, 0, 0}).find("voxel size"), std::string::npos);
  EXPECT_NE(grid_problem({4, 4, 4}, 0.001, {0, std::nan(""), 0}).find("origin[1]"), std::string::npos);
  EXPECT_NE(grid_problem({4, 4, 4}, 0.001, {0, 0, 263}).find("origin[2]"), std::string::npos);
  EXPECT_THROW(Volume({4, 4, 4}, 1e-300, {0, 0, 0}), InputError);
}

}  // namespace
}  // namespace holefill::volume
