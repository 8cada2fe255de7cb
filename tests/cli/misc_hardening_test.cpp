// End-to-end tests of issue 23's hardening of the command line (classes 5,
// 10, 11, 13): handles refuses an open mesh; messages name the user's file
// and flag, not the library's fields; jitter refuses translations out of
// range; the outputs of one command are distinct files. The helpers are
// those of cli_test.cpp (the real binary in a fresh folder, posix_spawn).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "cli_harness.h"
#include "core/core.h"
#include "io/io.h"
#include "mesh/mesh.h"
#include "scan/scan.h"
#include "volume/volume.h"

extern char** environ;

namespace holefill::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A tetrahedron `size_m` across as OBJ text; without its last face (open)
// when `open`.
std::string tetrahedron_obj(double size_m, bool open) {
  std::ostringstream s;
  s << "v 0 0 0\nv " << size_m << " 0 0\nv 0 " << size_m << " 0\nv 0 0 " << size_m << "\n";
  s << "f 1 3 2\nf 1 2 4\nf 1 4 3\n";
  if (!open) s << "f 2 3 4\n";
  return s.str();
}

// A cube 1 cm across (8 vertices, 12 triangles) missing the triangles of
// its two faces normal to z: open with two boundary loops.
std::string cube_without_z_faces_obj() {
  std::ostringstream s;
  for (int i = 0; i < 8; ++i)
    s << "v " << (i & 1) * 0.01 << " " << (i >> 1 & 1) * 0.01 << " " << (i >> 2) * 0.01 << "\n";
  // x = 0, x = 1, y = 0, y = 1 faces (1-based indices), outward.
  s << "f 1 5 7\nf 1 7 3\nf 2 4 8\nf 2 8 6\nf 1 2 6\nf 1 6 5\nf 3 7 8\nf 3 8 4\n";
  return s.str();
}

using CliHandlesInput = Cli;

TEST_F(CliHandlesInput, AnOpenMeshIsRefusedNamingTheFileAndItsBoundaryLoops) {
  write_text(at("open.obj"), tetrahedron_obj(0.01, true));
  expect_error(run({"handles", arg("open.obj")}), 2, {"open.obj", "open", "1 boundary loop(s)", "closed"});
  write_text(at("tube.obj"), cube_without_z_faces_obj());
  expect_error(run({"handles", arg("tube.obj")}), 2, {"tube.obj", "2 boundary loop(s)", "8 boundary edges"});
}

TEST_F(CliHandlesInput, AClosedMeshIsStillSearched) {
  write_text(at("closed.obj"), tetrahedron_obj(0.01, false));
  const RunResult r = run_ok({"handles", arg("closed.obj"), "--json"});
  EXPECT_EQ(parse_json(r).at("before").at("genus").get<int>(), 0) << r.out;
}

TEST_F(CliHandlesInput, AVoxelTooSmallForTheMeshNamesTheFileAndTheVoxelFlag) {
  write_text(at("big.obj"), tetrahedron_obj(40.0, false));
  const RunResult r = run({"handles", arg("big.obj"), "--max-memory", "0"});
  expect_error(r, 2, {"big.obj", "--voxel", "0.0005 m", "along x", "65536"});
  EXPECT_EQ(r.err.find("solid_of_mesh"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("voxel_size_m"), std::string::npos) << r.err;
}

using CliMessages = Cli;

TEST_F(CliMessages, MergeWithATinyVoxelNamesTheVoxelFlagNotTheDeepBackCount) {
  for (const std::string voxel : {"1e-300", "1e-30mm"}) {
    const RunResult r = run({"merge", kBunnyConf.string(), "-o", arg("v.hfv"), "--voxel", voxel, "--max-memory", "0"});
    expect_error(r, 2, {"--voxel", "more than 65536"});
    EXPECT_EQ(r.err.find("deep_back"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("0.000000"), std::string::npos) << r.err;
    expect_no_output(at("v.hfv"));
  }
}

#if HOLEFILL_WITH_VDB
TEST_F(CliMessages, ExportVdbOfAVolumeBelowOpenVdbsVoxelNamesTheInput) {
  volume::write_volume(volume::Volume({4, 4, 4}, 1e-5, {0, 0, 0}, volume::Element::empty()), at("tiny.hfv"));
  const RunResult r = run({"export-vdb", arg("tiny.hfv"), "-o", arg("out.vdb")});
  expect_error(r, 2, {"tiny.hfv", "voxel size 1e-05 m", "below OpenVDB's smallest"});
  EXPECT_EQ(r.err.find("out.vdb"), std::string::npos) << r.err;
  expect_no_output(at("out.vdb"));
}
#endif

using CliJitter = Cli;

TEST_F(CliJitter, ATranslationOutOfRangeIsRefusedNamingTheFlag) {
  for (const std::string t : {"1e300", "1e300mm", "2m", "1e39"}) {
    const RunResult r = run({"jitter", kBunnyConf.string(), "-o", arg("j.conf"), "--translation", t});
    expect_error(r, 2, {"--translation", "'" + t + "'", "more than 1 m"});
    expect_no_output(at("j.conf"));
  }
  for (const std::string deg : {"1e300", "181", "-1"})
    expect_error(run({"jitter", kBunnyConf.string(), "-o", arg("j.conf"), "--rotation-deg", deg}), 2,
                 {"--rotation-deg"});
}

TEST_F(CliJitter, ALargeButSaneJitterWritesFinitePoses) {
  run_ok({"jitter", kBunnyConf.string(), "-o", arg("j.conf"), "--translation", "1m", "--rotation-deg", "180"});
  const std::vector<scan::ConfEntry> entries = scan::read_conf(at("j.conf"));
  ASSERT_EQ(entries.size(), scan::read_conf(kBunnyConf).size());
  for (const scan::ConfEntry& e : entries) {
    for (int a = 0; a < 3; ++a) EXPECT_TRUE(std::isfinite(e.to_world.t[a])) << e.line;
    for (float c : e.to_world.q) EXPECT_TRUE(std::isfinite(c)) << e.line;
  }
}

// The lengths of scan-sim and synth go to float fields: out of range they
// became inf or 0, and the library's message named its field.
TEST_F(CliJitter, ScanSimAndSynthLengthsOutOfRangeAreRefusedNamingTheFlag) {
  write_text(at("t.obj"), tetrahedron_obj(0.01, false));
  const std::vector<std::pair<std::string, std::string>> sim = {
      {"--misalign", "1e300"},  {"--misalign", "2m"},      {"--noise", "1e300"},   {"--noise", "2m"},
      {"--turntable", "1e300"}, {"--turntable", "-1e300"}, {"--spacing", "1e300"}, {"--spacing", "1e-300"}};
  for (const auto& [flag, value] : sim) {
    const RunResult r = run({"scan-sim", arg("t.obj"), "-o", arg("sims"), flag, value});
    expect_error(r, 2, {flag, "'" + value + "'"});
    EXPECT_EQ(r.err.find("_m "), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(at("sims"))) << flag << " " << value;
  }
  for (const auto& [flag, value] : std::vector<std::pair<std::string, std::string>>{
           {"--voxel", "1e-300"}, {"--voxel", "1e300"}, {"--scale", "1e300"}, {"--scale", "0"}}) {
    const RunResult r = run({"synth", "sphere", "-o", arg("s.hfv"), flag, value});
    expect_error(r, 2, {flag});
    EXPECT_EQ(r.err.find("synth:"), std::string::npos) << r.err;
    expect_no_output(at("s.hfv"));
  }
}

using CliDistinctOutputs = Cli;

TEST_F(CliDistinctOutputs, ExportRawRefusesOneFileForTwoArraysNamingBothFlags) {
  volume::write_volume(volume::Volume({4, 4, 4}, 1e-3, {0, 0, 0}, volume::Element::unseen()), at("v.hfv"));
  fs::create_symlink("s.raw", at("link.raw"));
  fs::create_directories(at("sub"));
  // Each case: the flags' paths, and the two flags that share a file.
  const std::vector<std::pair<std::vector<std::string>, std::pair<std::string, std::string>>> cases = {
      {{"--states", "s.raw", "--distance", "s.raw"}, {"--states", "--distance"}},
      {{"--states", "s.raw", "--weight", "./sub/../s.raw"}, {"--states", "--weight"}},
      {{"--states", "s.raw", "--normals", "link.raw"}, {"--states", "--normals"}},
      {{"--states", "s.raw", "--distance", "d.raw", "--weight", arg("d.raw")}, {"--distance", "--weight"}},
  };
  for (const auto& [flags, pair] : cases) {
    std::vector<std::string> args = {"export-raw", arg("v.hfv")};
    args.insert(args.end(), flags.begin(), flags.end());
    expect_error(run(args), 1, {pair.first, pair.second, "same file"});
    expect_no_output(at("s.raw"));
    expect_no_output(at("d.raw"));
  }
  // A hard link to an existing file is the same file too.
  write_text(at("old.raw"), "old");
  fs::create_hard_link(at("old.raw"), at("hard.raw"));
  expect_error(run({"export-raw", arg("v.hfv"), "--states", "old.raw", "--distance", "hard.raw"}), 1,
               {"--states", "--distance", "same file"});
  EXPECT_EQ(read_text(at("old.raw")), "old");
  // Distinct files are written.
  run_ok({"export-raw", arg("v.hfv"), "--states", "s.raw", "--distance", "d.raw"});
  EXPECT_EQ(fs::file_size(at("s.raw")), 64u);
  EXPECT_EQ(fs::file_size(at("d.raw")), 256u);
}

TEST_F(CliDistinctOutputs, ReconstructRefusesAPictureThatIsItsMeshBeforeTheWork) {
  fs::create_symlink("out.ply", at("pic.png"));
  const RunResult r = run({"reconstruct", kBunnyConf.string(), "-o", arg("out.ply"), "--picture", arg("pic.png")});
  expect_error(r, 1, {"-o", "--picture", "same file"});
  EXPECT_EQ(r.err.find("merge "), std::string::npos) << "refused after the work: " << r.err;
  expect_no_output(at("out.ply"));
}

}  // namespace
}  // namespace holefill::test
