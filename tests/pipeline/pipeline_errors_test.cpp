// The pipeline's error paths: bad input files and bad options are refused
// with a message that names the file and line or the option, before any
// long work.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>

#include "pipeline/pipeline.h"
#include "synthetic_scans.h"

namespace holefill::pipeline {
namespace {

const std::filesystem::path kBunnyConf = HOLEFILL_DATA_DIR "/bunny/scans/bun.conf";

// The message of the exception `f` throws, or a failure if it throws another type.
template <typename E, typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "no exception of the expected type was thrown";
  return {};
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// A one-triangle range scan, enough for load_scans to accept the file.
void write_tiny_scan(const std::filesystem::path& path) {
  scan::RangeScan s;
  s.name = path.filename().string();
  s.cols = 2;
  s.rows = 2;
  s.points = {{0, 0, 0}, {0.001f, 0, 0}, {0, 0.001f, 0}};
  s.grid = {0, 1, 2, -1};
  scan::write_range_scan(s, path);
}

TEST(PipelineErrors, MissingConfIsAnIoErrorNamingTheFile) {
  const testing::TempDir dir;
  const auto conf = dir.path() / "absent.conf";
  const std::string what = message_of<IoError>([&] { reconstruct(conf, {.voxel_size_m = 0.002}); });
  EXPECT_NE(what.find("absent.conf"), std::string::npos) << what;
}

TEST(PipelineErrors, ConfNamingAMissingScanNamesTheConfLineAndScan) {
  const testing::TempDir dir;
  write_tiny_scan(dir.path() / "present.ply");
  write_text(dir.path() / "scans.conf",
             "# two scans, the second one missing\n"
             "bmesh present.ply 0 0 0 0 0 0 1\n"
             "bmesh missing.ply 0 0 0 0 0 0 1\n");
  const std::string what =
      message_of<InputError>([&] { reconstruct(dir.path() / "scans.conf", {.voxel_size_m = 0.002}); });
  EXPECT_NE(what.find("scans.conf:3"), std::string::npos) << what;
  EXPECT_NE(what.find("missing.ply"), std::string::npos) << what;
}

TEST(PipelineErrors, MalformedConfLineNamesTheLine) {
  const testing::TempDir dir;
  write_text(dir.path() / "bad.conf", "bmesh a.ply 1 2 3\n");
  const std::string what =
      message_of<InputError>([&] { reconstruct(dir.path() / "bad.conf", {.voxel_size_m = 0.002}); });
  EXPECT_NE(what.find("bad.conf:1"), std::string::npos) << what;
}

TEST(PipelineErrors, NonPositiveOrNanVoxelIsAnInputErrorNamingTheOption) {
  for (const double voxel : {0.0, -0.001, std::numeric_limits<double>::quiet_NaN()}) {
    const std::string what = message_of<InputError>([&] { reconstruct(kBunnyConf, {.voxel_size_m = voxel}); });
    EXPECT_NE(what.find("voxel"), std::string::npos) << voxel << ": " << what;
  }
}

TEST(PipelineErrors, NonPositiveVoxelIsRefusedForAVolumeToo) {
  const std::string what = message_of<InputError>([] {
    reconstruct_volume(volume::Volume({2, 2, 2}, 0.001, {0, 0, 0}), {.voxel_size_m = 0});
  });
  EXPECT_NE(what.find("voxel"), std::string::npos) << what;
}

TEST(PipelineErrors, NegativeThreadsIsAnInputError) {
  const std::string what =
      message_of<InputError>([] { reconstruct(kBunnyConf, {.voxel_size_m = 0.002, .threads = -1}); });
  EXPECT_NE(what.find("threads"), std::string::npos) << what;
}

TEST(PipelineErrors, UnknownFillerNameIsAnInputErrorNamingIt) {
  const std::string what = message_of<InputError>([] { parse_filler("zipper"); });
  EXPECT_NE(what.find("zipper"), std::string::npos) << what;
  EXPECT_THROW(parse_filler(""), InputError);
  EXPECT_THROW(parse_filler("Cut"), InputError);
}

TEST(PipelineErrors, FillerNamesRoundTrip) {
  for (const Filler f : {Filler::kCut, Filler::kVrip, Filler::kFan, Filler::kNone}) EXPECT_EQ(parse_filler(name(f)), f);
}

TEST(PipelineErrors, BadRecipeIsAnInputErrorNamingTheStepBeforeLoading) {
  // A .conf that cannot be read: the recipe must be refused first.
  const testing::TempDir dir;
  const auto conf = dir.path() / "absent.conf";
  for (const std::string recipe : {"melt:1", "erode:x", "dilate:0"}) {
    const std::string what =
        message_of<InputError>([&] { reconstruct(conf, {.voxel_size_m = 0.002, .recipe = recipe}); });
    EXPECT_NE(what.find(recipe.substr(0, recipe.find(':'))), std::string::npos) << recipe << ": " << what;
  }
}

}  // namespace
}  // namespace holefill::pipeline
