#include <gtest/gtest.h>

#include <string>

#include "scan/scan.h"
#include "scan_test_util.h"

namespace holefill::scan {
namespace {

std::string error_of(std::string_view text, std::string_view name = "bun.conf") {
  try {
    parse_conf(text, name, "/data");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ScanParseConf, ReadsBmeshLinesAndSkipsCameraAndMesh) {
  const auto entries = parse_conf(
      "camera 0 0 0 0 0 0 1\r\n"
      "mesh ref.ply 0 0 0 0 0 0 1\r\n"
      "\r\n"
      "# a comment\n"
      "bmesh a.ply 1 2 3 0 0 0 2\r\n"
      "bmesh sub/b.ply -0.5 1e-3 +2 0 1 0 0",
      "x.conf", "/data");
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].file, std::filesystem::path("/data/a.ply"));
  EXPECT_EQ(entries[0].line, 5);
  EXPECT_EQ(entries[0].to_world.t, (Vec3f{1, 2, 3}));
  // The quaternion is normalized when read.
  EXPECT_FLOAT_EQ(entries[0].to_world.q[3], 1.0f);
  EXPECT_EQ(entries[1].file, std::filesystem::path("/data/sub/b.ply"));
  EXPECT_EQ(entries[1].line, 6);
  EXPECT_FLOAT_EQ(entries[1].to_world.t.y, 1e-3f);
  EXPECT_FLOAT_EQ(entries[1].to_world.t.z, 2.0f);
}

TEST(ScanParseConf, WrongNumberOfFieldsNamesFileLineAndCount) {
  EXPECT_EQ(error_of("camera 0 0 0 0 0 0 1\nbmesh a.ply 0 0 0 0 0 0 1\nbmesh b.ply 1 2 3 4 5\n"),
            "bun.conf:3: bmesh needs a file and 7 numbers, found 5");
  EXPECT_EQ(error_of("bmesh\n"), "bun.conf:1: bmesh needs a file and 7 numbers, found 0");
  EXPECT_EQ(error_of("bmesh a.ply 1 2 3 4 5 6 7 8\n"), "bun.conf:1: bmesh needs a file and 7 numbers, found 8");
}

TEST(ScanParseConf, NonNumericFieldNamesLineAndField) {
  EXPECT_EQ(error_of("\nbmesh a.ply 0 0 0 abc 0 0 1\n"), "bun.conf:2: bmesh field qx: 'abc' is not a number");
  EXPECT_EQ(error_of("bmesh a.ply 0 0 1.5x 0 0 0 1\n"), "bun.conf:1: bmesh field tz: '1.5x' is not a number");
}

TEST(ScanParseConf, NonFiniteFieldIsAnError) {
  EXPECT_EQ(error_of("bmesh a.ply 0 nan 0 0 0 0 1\n"), "bun.conf:1: bmesh field ty: 'nan' is not finite");
  EXPECT_EQ(error_of("bmesh a.ply 1e39 0 0 0 0 0 1\n"), "bun.conf:1: bmesh field tx: '1e39' is not finite");
}

TEST(ScanParseConf, ZeroQuaternionIsAnError) {
  EXPECT_EQ(error_of("bmesh a.ply 0 0 0 0 0 0 0\n"), "bun.conf:1: bmesh quaternion is zero");
}

TEST(ScanParseConf, UnknownKeywordIsAnError) {
  EXPECT_EQ(error_of("bmesh a.ply 0 0 0 0 0 0 1\nscan a.ply\n"),
            "bun.conf:2: unknown keyword 'scan' (expected bmesh, camera or mesh)");
}

TEST(ScanReadConf, ResolvesFilesAgainstTheConfFolderAndNamesTheFile) {
  testing::TempDir dir("conf");
  testing::write_text(dir / "my.conf", "bmesh s.ply 0 0 0 0 0 0 1\nbmesh t.ply 0 0\n");
  try {
    read_conf(dir / "my.conf");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "my.conf:2: bmesh needs a file and 7 numbers, found 2");
  }
  testing::write_text(dir / "my.conf", "bmesh s.ply 0 0 0 0 0 0 1\n");
  const auto entries = read_conf(dir / "my.conf");
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].file, dir / "s.ply");
}

TEST(ScanReadConf, MissingFileIsAnIoError) { EXPECT_THROW(read_conf("/nonexistent/holefill/x.conf"), IoError); }

TEST(ScanWriteConf, RoundTripsThroughReadConf) {
  testing::TempDir dir("conf_rt");
  std::vector<ConfEntry> entries(2);
  entries[0].file = "a.ply";
  entries[0].to_world = {{0.125f, -1e-5f, 3}, {0, 0, 0, 1}};
  entries[1].file = "b.ply";
  entries[1].to_world = {{-0.0520211f, -0.000383981f, -0.0109223f}, {0.00548449f, -0.294635f, -0.0038555f, 0.955586f}};
  write_conf(entries, dir / "x.conf");
  const auto back = read_conf(dir / "x.conf");
  ASSERT_EQ(back.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(back[i].file, dir / entries[i].file);
    EXPECT_EQ(back[i].line, i + 1);
    EXPECT_EQ(back[i].to_world.t, entries[i].to_world.t);
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(back[i].to_world.q[k], entries[i].to_world.q[k], 1e-6f);
  }
}

}  // namespace
}  // namespace holefill::scan
