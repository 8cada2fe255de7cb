// End-to-end tests of the memory bounds of the command line (issue 23):
// every command that can allocate a lot estimates it first and refuses
// (exit 6, naming the estimate and --max-memory) before allocating, and
// --max-memory takes a size or 0, nothing else (exit 2). Inputs are tiny
// files that declare huge grids, so each refusal must come fast. The
// harness (spawning the real binary in a fresh folder) is cli_test.cpp's.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "cli_harness.h"
#include "core/core.h"
#include "io/io.h"
#include "volume/volume.h"

extern char** environ;

namespace holefill::test {
namespace {

namespace fs = std::filesystem;

using CliMemory = Cli;

constexpr auto kFast = std::chrono::seconds(20);  // a refusal must come long before the work would end

#if HOLEFILL_WITH_VDB
// A voxel of 1 mm, SEEN at distance -0.5 voxel with weight 1.
volume::Element seen_element() { return volume::Element::seen(-0.5f, 1.0f, {0, 0, 1}); }

TEST_F(CliMemory, ExportVdbOfAHugeSeenBlockIsRefusedBeforeItsTrees) {
  // 65536 x 256 x 256 SEEN voxels in a file of about 1 MB: OpenVDB would
  // need some 90 GB of leaves.
  volume::write_volume(volume::Volume({volume::kMaxDimension, 256, 256}, 0.001, {0, 0, 0}, seen_element()),
                       at("block.hfv"));
  expect_error(run({"export-vdb", arg("block.hfv"), "-o", arg("b.vdb"), "--max-memory", "8GB"}, kFast), 6,
               {"export-vdb needs about", "GB", "block.hfv", "65536 x 256 x 256", "(--max-memory)"});
  expect_no_output(at("b.vdb"));
  // The default limit (half of this machine's memory) refuses it as well.
  expect_error(run({"export-vdb", arg("block.hfv"), "-o", arg("b.vdb")}, kFast), 6, {"export-vdb needs about"});
  expect_no_output(at("b.vdb"));
}

TEST_F(CliMemory, ExportVdbOfASmallVolumeFitsItsEstimate) {
  volume::Volume v({40, 30, 20}, 0.001, {0, 0, 0}, volume::Element::empty());
  std::vector<volume::Element> line(40, volume::Element::unseen());
  for (int x = 10; x < 20; ++x) line[static_cast<std::size_t>(x)] = seen_element();
  for (int z = 5; z < 15; ++z)
    for (int y = 5; y < 25; ++y) v.write_line(y, z, line);
  volume::write_volume(v, at("small.hfv"));
  run_ok({"export-vdb", arg("small.hfv"), "-o", arg("s.vdb"), "--max-memory", "50MB"});
  EXPECT_TRUE(fs::exists(at("s.vdb")));
  // Its trees are a few leaves: a kilobyte is too little.
  expect_error(run({"export-vdb", arg("small.hfv"), "-o", arg("t.vdb"), "--max-memory", "1kB"}, kFast), 6,
               {"export-vdb needs about", "(--max-memory)"});
  expect_no_output(at("t.vdb"));
}
#endif

// A closed tetrahedron `size_m` across.
void write_tetrahedron(const fs::path& path, float size_m) {
  Mesh m;
  m.positions = {{0, 0, 0}, {size_m, 0, 0}, {0, size_m, 0}, {0, 0, size_m}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  io::write_mesh(m, path);
}

TEST_F(CliMemory, HandlesOfAHugeMeshIsRefusedBeforeItIsVoxelised) {
  // 30 m at the default 0.5 mm: a 60005^3 grid.
  write_tetrahedron(at("tet.ply"), 30.0f);
  expect_error(run({"handles", arg("tet.ply"), "--max-memory", "8GB"}, kFast), 6,
               {"handles needs about", "60005 x 60005 x 60005 grid", "--voxel 0.5 mm", "(--max-memory)"});
  expect_error(run({"handles", arg("tet.ply")}, kFast), 6, {"handles needs about"});
  // A small one at the same voxel passes.
  write_tetrahedron(at("small.ply"), 0.01f);
  run_ok({"handles", arg("small.ply")});
}

TEST_F(CliMemory, ExtractCountsTheMeshOfAHugeUnseenVolume) {
  // All UNSEEN, 65536 x 256 x 256: closed by the filler, the mesh is the
  // grid's box, some 67 M vertices and 134 M faces (gigabytes), though the
  // SEEN voxels (none) and the slabs are small.
  volume::write_volume(volume::Volume({volume::kMaxDimension, 256, 256}, 0.001, {0, 0, 0}, volume::Element::unseen()),
                       at("unseen.hfv"));
  expect_error(run({"extract", arg("unseen.hfv"), "-o", arg("m.ply"), "--max-memory", "4GB", "--threads", "1"}, kFast),
               6, {"extract needs about", "a mesh of about 67", "vertices", "(--max-memory)"});
  expect_no_output(at("m.ply"));
  // Without the filler there is nothing to contour.
  run_ok({"extract", arg("unseen.hfv"), "-o", arg("n.ply"), "--fill", "none", "--max-memory", "4GB", "--threads", "1"});
  EXPECT_EQ(io::read_mesh(at("n.ply")).face_count(), 0u);
}

TEST_F(CliMemory, ExtractOfAHugeEmptyVolumeIsQuick) {
  // 65536 x 1024 x 1024 EMPTY (6.9e10 voxels) in a 5 MB file: no edge
  // crosses the surface, so the empty mesh comes without visiting a cell.
  volume::write_volume(volume::Volume({volume::kMaxDimension, 1024, 1024}, 0.001, {0, 0, 0}, volume::Element::empty()),
                       at("huge.hfv"));
  const RunResult r = run({"extract", arg("huge.hfv"), "-o", arg("m.ply"), "--max-memory", "8GB"}, kFast);
  EXPECT_EQ(r.status, 0) << describe(r);
  EXPECT_EQ(io::read_mesh(at("m.ply")).face_count(), 0u);
}

TEST_F(CliMemory, ExtractEstimateCoversTheMeshItMakes) {
  // A SEEN slab across the grid: the estimate grows with the mesh, and a
  // limit below it is refused.
  volume::Volume v({64, 64, 64}, 0.001, {0, 0, 0}, volume::Element::empty());
  std::vector<volume::Element> line(64, volume::Element::empty());
  for (int z = 0; z < 64; ++z)
    for (int y = 0; y < 64; ++y) {
      for (int x = 0; x < 64; ++x)
        line[static_cast<std::size_t>(x)] =
            x < 30 ? volume::Element::unseen() : (x < 34 ? volume::Element::seen(31.5f - x, 1, {1, 0, 0}) : line[0]);
      v.write_line(y, z, line);
    }
  volume::write_volume(v, at("slab.hfv"));
  run_ok({"extract", arg("slab.hfv"), "-o", arg("m.ply"), "--threads", "1", "--max-memory", "20MB"});
  expect_error(run({"extract", arg("slab.hfv"), "-o", arg("n.ply"), "--threads", "1", "--max-memory", "200kB"}, kFast),
               6, {"extract needs about", "vertices", "(--max-memory)"});
  expect_no_output(at("n.ply"));
}

TEST_F(CliMemory, OpsParsesAndEnforcesMaxMemory) {
  volume::write_volume(volume::Volume({64, 64, 64}, 0.001, {0, 0, 0}, volume::Element::unseen()), at("v.hfv"));
  for (const char* bad : {"12XB", "nan", "-1", "", "0.4B"})
    expect_error(run({"ops", arg("v.hfv"), "-o", arg("o.hfv"), "--ops", "erode:1", "--max-memory", bad}, kFast), 2,
                 {"--max-memory", std::string("'") + bad + "'"});
  expect_error(run({"ops", arg("v.hfv"), "-o", arg("o.hfv"), "--ops", "erode:1", "--max-memory", "1B"}, kFast), 6,
               {"ops needs about", "1 step(s)", "(--max-memory)"});
  write_text(at("r.txt"), "dilate:1\n");
  expect_error(run({"ops", arg("v.hfv"), "-o", arg("o.hfv"), "--recipe", arg("r.txt"), "--max-memory", "1B"}, kFast), 6,
               {"ops needs about", "(--max-memory)"});
  expect_no_output(at("o.hfv"));
  run_ok({"ops", arg("v.hfv"), "-o", arg("o.hfv"), "--ops", "erode:1", "--max-memory", "1GB"});
  run_ok({"ops", arg("v.hfv"), "-o", arg("p.hfv"), "--ops", "erode:1", "--max-memory", "0"});
}

TEST_F(CliMemory, EveryCommandRefusesASizeThatIsNotOne) {
  volume::write_volume(volume::Volume({16, 16, 16}, 0.001, {0, 0, 0}, volume::Element::unseen()), at("v.hfv"));
  write_tetrahedron(at("tet.ply"), 0.01f);
  std::vector<std::vector<std::string>> commands = {
      {"merge", kBunnyConf.string(), "--voxel", "2mm", "-o", arg("m.hfv")},
      {"reconstruct", kBunnyConf.string(), "--voxel", "2mm", "-o", arg("r.ply")},
      {"extract", arg("v.hfv"), "-o", arg("e.ply")},
      {"handles", arg("tet.ply")},
      {"holes", arg("v.hfv"), "--filled"},
      {"ops", arg("v.hfv"), "-o", arg("o.hfv"), "--ops", "erode:1"},
      {"slice", arg("v.hfv"), "--axis", "z", "--index", "0", "-o", arg("s.png")},
  };
  if (HOLEFILL_WITH_VDB) {
    run_ok({"export-vdb", arg("v.hfv"), "-o", arg("v.vdb")});
    commands.push_back({"import-vdb", arg("v.vdb"), "-o", arg("i.hfv")});
    commands.push_back({"export-vdb", arg("v.hfv"), "-o", arg("x.vdb")});
  }
  // Below a byte would round to 0, "no limit"; '' is no size at all.
  for (const std::string bad : {"", "0.4B", "1e-10GB", "-1", "-0", "nan", "inf", "12XB", "1e400"})
    for (std::vector<std::string> args : commands) {
      const std::string name = args[0];
      args.insert(args.end(), {"--max-memory", bad});
      SCOPED_TRACE(name + " --max-memory '" + bad + "'");
      expect_error(run(args, kFast), 2, {"--max-memory", "'" + bad + "'"});
    }
  for (const char* out : {"m.hfv", "r.ply", "e.ply", "o.hfv", "s.png", "i.hfv", "x.vdb"}) expect_no_output(at(out));
  // 0 is no limit; a byte and more are sizes (refused here as too small).
  run_ok({"extract", arg("v.hfv"), "-o", arg("e.ply"), "--max-memory", "0"});
  run_ok({"extract", arg("v.hfv"), "-o", arg("f.ply"), "--max-memory", "0GB"});
  expect_error(run({"extract", arg("v.hfv"), "-o", arg("g.ply"), "--max-memory", "1B"}, kFast), 6,
               {"extract needs about", "more than the limit of 1 bytes (--max-memory)"});
}

}  // namespace
}  // namespace holefill::test
