// End-to-end tests of the `holefill` command line. Each test runs the real
// binary in a fresh temporary folder with posix_spawn, captures stdout,
// stderr and the exit status, and reads the files it wrote back with the
// library. The contract under test (apps/holefill/cli.h, main.cpp):
// usage errors exit 1, InputError 2, IoError 3, each with one line on
// stderr starting "holefill: "; outputs are written atomically, so a failed
// command leaves neither its output nor a temporary file behind.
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

// Every field of the CLI's topology JSON equals the library's report.
void expect_report_json(const json& j, const mesh::TopologyReport& r) {
  EXPECT_EQ(j.at("vertices").get<std::size_t>(), r.vertices);
  EXPECT_EQ(j.at("isolated_vertices").get<std::size_t>(), r.isolated_vertices);
  EXPECT_EQ(j.at("edges").get<std::size_t>(), r.edges);
  EXPECT_EQ(j.at("faces").get<std::size_t>(), r.faces);
  EXPECT_EQ(j.at("components").get<std::size_t>(), r.components);
  EXPECT_EQ(j.at("boundary_loops").get<std::size_t>(), r.boundary_loops);
  EXPECT_EQ(j.at("boundary_edges").get<std::size_t>(), r.boundary_edges);
  EXPECT_EQ(j.at("nonmanifold_edges").get<std::size_t>(), r.nonmanifold_edges);
  EXPECT_EQ(j.at("nonmanifold_vertices").get<std::size_t>(), r.nonmanifold_vertices);
  EXPECT_EQ(j.at("degenerate_faces").get<std::size_t>(), r.degenerate_faces);
  EXPECT_EQ(j.at("duplicate_faces").get<std::size_t>(), r.duplicate_faces);
  EXPECT_EQ(j.at("euler").get<std::int64_t>(), r.euler);
  EXPECT_EQ(j.at("manifold").get<bool>(), r.is_manifold);
  EXPECT_EQ(j.at("closed").get<bool>(), r.is_closed);
  if (r.genus)
    EXPECT_EQ(j.at("genus").get<std::int64_t>(), *r.genus);
  else
    EXPECT_TRUE(j.at("genus").is_null());
  EXPECT_EQ(j.at("largest_component_faces").get<std::size_t>(), r.largest_component_faces);
}

// A closed tetrahedron, outward normals.
Mesh tetrahedron() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

constexpr const char* kAsciiTetraHeader =
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 4\nproperty list uchar int vertex_indices\nend_header\n";
constexpr const char* kAsciiTetraVertices = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n";

// ---------------------------------------------------------------------------
// Usage: help and parse errors (exit 0 and 1)

using CliUsage = Cli;

TEST_F(CliUsage, HelpExitsZeroAndListsEveryCommand) {
  const RunResult r = run({"--help"});
  EXPECT_EQ(r.status, 0) << describe(r);
  for (const char* command :
       {"stats",  "fill-fan", "render",  "info",       "import-raw",  "export-raw",    "ops",     "extract",
        "slice",  "synth",    "merge",   "scan-sim",   "reconstruct", "results-table", "handles", "align",
        "jitter", "holes",    "compare", "import-vri", "export-vdb",  "import-vdb"})
    EXPECT_NE(r.out.find(command), std::string::npos) << command << " not in:\n" << r.out;
}

// --version: the project's version, and the commit where built from a git
// checkout, on one line, exit 0.
TEST_F(CliUsage, VersionNamesTheVersionAndTheCommit) {
  const RunResult r = run({"--version"});
  EXPECT_EQ(r.status, 0) << describe(r);
  EXPECT_EQ(r.out.rfind("holefill 0.", 0), 0u) << r.out;
  if (fs::exists(fs::path(HOLEFILL_DATA_DIR).parent_path() / ".git")) {
    EXPECT_NE(r.out.find("(git "), std::string::npos) << r.out;
  }
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
}

TEST_F(CliUsage, UnknownCommandExitsOne) {
  const RunResult r = run({"frobnicate"});
  EXPECT_EQ(r.status, 1) << describe(r);
}

TEST_F(CliUsage, NoCommandExitsOne) {
  const RunResult r = run({});
  EXPECT_EQ(r.status, 1) << describe(r);
}

TEST_F(CliUsage, MissingRequiredPositionalExitsOne) {
  const RunResult r = run({"stats"});
  EXPECT_EQ(r.status, 1) << describe(r);
  EXPECT_NE(r.err.find("MESH"), std::string::npos) << r.err;
}

TEST_F(CliUsage, MissingRequiredOutputExitsOneAndWritesNothing) {
  const RunResult r = run({"fill-fan", kBunnyMesh.string()});
  EXPECT_EQ(r.status, 1) << describe(r);
  EXPECT_NE(r.err.find("--output"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_empty(at(".")));
}

TEST_F(CliUsage, UnknownOptionExitsOne) {
  const RunResult r = run({"stats", kBunnyMesh.string(), "--frobnicate"});
  EXPECT_EQ(r.status, 1) << describe(r);
}

struct HelpCase {
  const char* command;
  std::vector<const char*> options;
};

class CliCommandHelp : public ::testing::TestWithParam<HelpCase> {};

TEST_P(CliCommandHelp, ExitsZeroAndListsTheOptions) {
  const TempFolder folder("help");
  const RunResult r =
      run_holefill({GetParam().command, "--help"}, folder.work(), folder.capture(), std::chrono::seconds(30));
  EXPECT_EQ(r.status, 0) << describe(r);
  for (const char* option : GetParam().options)
    EXPECT_NE(r.out.find(option), std::string::npos) << option << " not in:\n" << r.out;
}

INSTANTIATE_TEST_SUITE_P(
    EveryCommand, CliCommandHelp,
    ::testing::Values(
        HelpCase{"stats", {"MESH", "--json"}}, HelpCase{"compare", {"MESH", "REFERENCE", "--cone", "--json"}},
        HelpCase{"fill-fan", {"IN", "--output", "--min-component-faces", "--json"}},
        HelpCase{"render", {"MESH", "--output", "--view", "--size", "--caption", "--no-boundary"}},
        HelpCase{"info", {"VOL", "--json"}},
        HelpCase{"import-raw",
                 {"--dims", "--states", "--distance", "--weight", "--normals", "--voxel", "--origin", "--output"}},
        HelpCase{"export-raw", {"VOL", "--states", "--distance", "--weight", "--normals"}},
        HelpCase{"import-vri", {"VRI", "--output", "--ramp-width"}},
        HelpCase{"export-vdb", {"VOL", "--output", "--compression", "--half"}},
        HelpCase{"import-vdb", {"VDB", "--output", "--max-memory"}},
        HelpCase{"view", {"VOLUME", "--port", "--open", "--voxel", "--threads"}},
        HelpCase{"ops",
                 {"IN", "--output", "--ops", "--recipe", "--box", "--tolerance", "--threads", "--per-hole", "--hole",
                  "--min-area", "--margin", "diffuse-normal:N"}},
        HelpCase{"extract", {"VOL", "--output", "--fill", "--threads", "--json"}},
        HelpCase{"slice", {"VOL", "--axis", "--index", "--view", "--output", "--all", "--scale", "--no-legend"}},
        HelpCase{
            "synth",
            {"SHAPE", "--output", "--voxel", "--views", "--noise", "--seed", "--margin", "--ramp-voxels", "--scale"}},
        HelpCase{"merge",
                 {"SCANS", "--output", "--voxel", "--ramp-voxels", "--no-carve", "--deep-back", "--margin-voxels",
                  "--threads"}},
        HelpCase{
            "scan-sim",
            {"MESH", "--output", "--views", "--layout", "--spacing", "--noise", "--misalign", "--seed", "--ascii"}},
        HelpCase{"reconstruct",
                 {"SCANS", "--output", "--voxel", "--ops", "--fill", "--picture", "--view", "--view-port",
                  "--keep-volume", "--evaluate", "--json", "--handle-loop", "--no-handle-removal", "--genus-target",
                  "--keep-components", "--handle-method", "--caps", "--cap-continuity", "--deep-back"}},
        HelpCase{"results-table", {"JSON", "--output", "--title", "--preamble"}},
        HelpCase{"handles", {"INPUT", "--filled", "--voxel", "--radius", "--picture", "--json"}},
        HelpCase{"align",
                 {"SCANS", "--output", "--fixed", "--initial-distance", "--final-distance", "--sample-spacing",
                  "--measure", "--json", "--threads"}},
        HelpCase{"jitter", {"SCANS", "--output", "--translation", "--rotation-deg", "--seed"}},
        HelpCase{"holes", {"VOL", "--filled", "--min-area", "--json"}}),
    [](const ::testing::TestParamInfo<HelpCase>& info) {
      std::string name = info.param.command;
      std::replace(name.begin(), name.end(), '-', '_');
      return name;
    });

// ---------------------------------------------------------------------------
// Bad input files: exit 2 (malformed) or 3 (cannot be read), one line on
// stderr naming the file and the place.

using CliInputErrors = Cli;

TEST_F(CliInputErrors, EmptyPlyExitsTwoNamingTheFile) {
  write_text(at("empty.ply"), "");
  expect_error(run({"fill-fan", arg("empty.ply"), "-o", arg("out.ply")}), 2, {"empty.ply", "empty file"});
  expect_no_output(at("out.ply"));
}

TEST_F(CliInputErrors, GarbageBytesExitTwoNamingTheFirstLine) {
  std::string garbage(4096, '\0');
  std::mt19937 rng(7);
  for (char& c : garbage) c = static_cast<char>(rng());
  garbage[0] = 'G';  // never "ply"
  write_text(at("garbage.ply"), garbage);
  expect_error(run({"fill-fan", arg("garbage.ply"), "-o", arg("out.ply")}), 2, {"garbage.ply", "first line"});
  expect_no_output(at("out.ply"));
}

TEST_F(CliInputErrors, TruncatedBinaryPlyExitsTwoNamingTheElement) {
  io::write_mesh_ply(tetrahedron(), at("whole.ply"));
  const std::string bytes = read_text(at("whole.ply"));
  write_text(at("cut.ply"), bytes.substr(0, bytes.size() - 7));  // into the last face
  const RunResult r = run({"fill-fan", arg("cut.ply"), "-o", arg("out.ply")});
  expect_error(r, 2, {"cut.ply", "element face"});
  expect_no_output(at("out.ply"));
}

TEST_F(CliInputErrors, TruncatedAsciiPlyExitsTwoNamingTheElement) {
  write_text(at("cut.ply"), std::string(kAsciiTetraHeader) + kAsciiTetraVertices + "3 0 2 1\n3 0 1 3\n");
  expect_error(run({"stats", arg("cut.ply")}), 2, {"cut.ply", "element face 2"});
}

TEST_F(CliInputErrors, FaceIndexOutOfRangeExitsTwoNamingTheFace) {
  write_text(at("bad_index.ply"),
             std::string(kAsciiTetraHeader) + kAsciiTetraVertices + "3 0 2 1\n3 0 1 9\n3 0 3 2\n3 1 2 3\n");
  expect_error(run({"fill-fan", arg("bad_index.ply"), "-o", arg("out.ply")}), 2,
               {"bad_index.ply", "element face 1", "9"});
  expect_no_output(at("out.ply"));
}

TEST_F(CliInputErrors, MisspeltHeaderTypeExitsTwoNamingTheHeaderLine) {
  std::string text = std::string(kAsciiTetraHeader) + kAsciiTetraVertices + "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  text.replace(text.find("float y"), 5, "flot");
  write_text(at("typo.ply"), text);
  expect_error(run({"render", arg("typo.ply"), "-o", arg("out.png")}), 2, {"typo.ply", "header line 5", "flot"});
  expect_no_output(at("out.png"));
}

TEST_F(CliInputErrors, NonFiniteCoordinateExitsTwoNamingTheVertex) {
  write_text(at("nan.ply"), std::string(kAsciiTetraHeader) + "0 0 0\n1 0 0\n0 nan 0\n0 0 1\n" +
                                "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  expect_error(run({"stats", arg("nan.ply")}), 2, {"nan.ply", "vertex 2"});
}

TEST_F(CliInputErrors, MissingMeshExitsThreeNamingTheFile) {
  expect_error(run({"stats", arg("no_such.ply")}), 3, {"no_such.ply"});
}

TEST_F(CliInputErrors, MissingVolumeExitsThreeNamingTheFile) {
  expect_error(run({"info", arg("no_such.hfv")}), 3, {"no_such.hfv"});
}

// -o naming a FIFO is refused before the work (exit 2, the FIFO left as
// it is); -o naming a link writes the file it points to, the link kept.
TEST_F(CliInputErrors, OutputIsNeverAFifoAndLinksAreFollowed) {
  ASSERT_EQ(::mkfifo(at("pipe.ply").c_str(), 0600), 0);
  expect_error(run({"fill-fan", kBunnyMesh.string(), "-o", arg("pipe.ply")}), 2, {"pipe.ply", "is a FIFO"});
  expect_error(run({"reconstruct", kBunnyConf.string(), "-o", arg("pipe.ply")}), 2, {"-o", "pipe.ply", "is a FIFO"});
  EXPECT_TRUE(fs::is_fifo(fs::status(at("pipe.ply"))));
  fs::create_symlink("target.ply", at("link.ply"));
  run_ok({"fill-fan", kBunnyMesh.string(), "-o", arg("link.ply")});
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(at("link.ply"))));
  EXPECT_GT(io::read_mesh(at("target.ply")).triangles.size(), 60000u);
}

// A directory or a FIFO where a file is expected: bad input, named, refused
// before it is opened (a FIFO with no writer would block the reader).
TEST_F(CliInputErrors, DirectoryOrFifoAsInputExitsTwoNamingIt) {
  fs::create_directories(at("folder.ply"));
  expect_error(run({"stats", arg("folder.ply")}), 2, {"folder.ply", "is a directory"});
  fs::create_directories(at("folder.hfv"));
  expect_error(run({"info", arg("folder.hfv")}), 2, {"folder.hfv", "is a directory"});
  fs::create_directories(at("folder.conf"));
  expect_error(run({"reconstruct", arg("folder.conf"), "-o", arg("out.ply")}), 2, {"folder.conf", "is a directory"});
  expect_no_output(at("out.ply"));
  ASSERT_EQ(::mkfifo(at("pipe.ply").c_str(), 0600), 0);
  expect_error(run({"stats", arg("pipe.ply")}), 2, {"pipe.ply", "is a FIFO"});
}

class CliVolumeErrors : public Cli {
 protected:
  void SetUp() override {
    run_ok({"synth", "sphere", "-o", arg("good.hfv"), "--voxel", "0.2", "--views", "6"});
    bytes_ = read_text(at("good.hfv"));
    ASSERT_GT(bytes_.size(), 80u);
  }
  std::string bytes_;
};

TEST_F(CliVolumeErrors, FlippedByteExitsTwoWithChecksumMismatch) {
  std::string damaged = bytes_;
  damaged[68 + (damaged.size() - 72) / 2] ^= 0x10;  // inside the scanlines
  write_text(at("damaged.hfv"), damaged);
  expect_error(run({"ops", arg("damaged.hfv"), "-o", arg("out.hfv"), "--ops", "erode:1"}), 2,
               {"damaged.hfv", "checksum mismatch"});
  expect_no_output(at("out.hfv"));
}

TEST_F(CliVolumeErrors, ForeignFileExitsTwoWithBadMagic) {
  write_text(at("foreign.hfv"), read_text(kBunnyMesh).substr(0, 4096));
  expect_error(run({"info", arg("foreign.hfv")}), 2, {"foreign.hfv", "bad magic"});
}

TEST_F(CliVolumeErrors, TruncatedFileExitsTwoNamingTheFile) {
  write_text(at("part.hfv"), bytes_.substr(0, bytes_.size() / 2));
  expect_error(run({"extract", arg("part.hfv"), "-o", arg("out.ply")}), 2, {"part.hfv", "truncated"});
  expect_no_output(at("out.ply"));
}

// CRC-32 (IEEE, reflected 0xEDB88320), as the .hfv trailer.
std::uint32_t crc32(std::string_view bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (const char c : bytes) {
    crc ^= static_cast<unsigned char>(c);
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

TEST_F(CliVolumeErrors, OutOfRangeHeaderFieldExitsTwoNamingTheField) {
  // dims y = 0 with a correct checksum, so the header check itself must catch it.
  std::string damaged = bytes_;
  const std::int32_t zero = 0;
  std::memcpy(damaged.data() + 20, &zero, 4);
  const std::uint32_t crc = crc32(std::string_view(damaged).substr(0, damaged.size() - 4));
  for (int i = 0; i < 4; ++i) damaged[damaged.size() - 4 + i] = static_cast<char>((crc >> (8 * i)) & 0xFF);
  write_text(at("header.hfv"), damaged);
  expect_error(run({"slice", arg("header.hfv"), "--index", "0", "-o", arg("out.png")}), 2,
               {"header.hfv", "header", "dims[1]"});
  expect_no_output(at("out.png"));
}

using CliConfErrors = Cli;

TEST_F(CliConfErrors, MalformedBmeshLineExitsTwoNamingTheLine) {
  fs::copy_file(kBunnyConf.parent_path() / "bun000.ply", at("bun000.ply"));
  write_text(at("bad.conf"), "bmesh bun000.ply 0 0 0 0 0 0 1\nbmesh bun000.ply 1 2 3 4\n");
  expect_error(run({"merge", arg("bad.conf"), "-o", arg("out.hfv"), "--voxel", "3mm"}), 2,
               {"bad.conf:2", "bmesh needs a file and 7 numbers, found 4"});
  expect_no_output(at("out.hfv"));
}

TEST_F(CliConfErrors, NonNumericFieldExitsTwoNamingTheField) {
  write_text(at("bad.conf"), "\nbmesh bun000.ply 0 0 0 abc 0 0 1\n");
  expect_error(run({"reconstruct", arg("bad.conf"), "-o", arg("out.ply"), "--voxel", "3mm"}), 2,
               {"bad.conf:2", "qx", "abc"});
  expect_no_output(at("out.ply"));
}

TEST_F(CliConfErrors, MissingScanExitsTwoNamingTheConfLine) {
  write_text(at("missing.conf"), "camera 0 0 0 0 0 0 1\nbmesh gone.ply 0 0 0 0 0 0 1\n");
  expect_error(run({"merge", arg("missing.conf"), "-o", arg("out.hfv"), "--voxel", "3mm"}), 2,
               {"missing.conf:2", "gone.ply"});
  expect_no_output(at("out.hfv"));
}

TEST_F(CliConfErrors, MissingConfExitsThree) {
  expect_error(run({"merge", arg("no_such.conf"), "-o", arg("out.hfv"), "--voxel", "3mm"}), 3, {"no_such.conf"});
  expect_no_output(at("out.hfv"));
}

using CliRawErrors = Cli;

TEST_F(CliRawErrors, WrongSizeExitsTwoNamingTheFileAndSizes) {
  write_text(at("states.raw"), std::string(23, '\1'));
  expect_error(run({"import-raw", "--dims", "2", "3", "4", "--states", arg("states.raw"), "-o", arg("out.hfv")}), 2,
               {"states.raw", "23 bytes", "expected 24"});
  expect_no_output(at("out.hfv"));
}

TEST_F(CliRawErrors, UnknownStateExitsTwoNamingTheVoxel) {
  std::string states(24, '\1');
  states[17] = 7;
  write_text(at("states.raw"), states);
  expect_error(run({"import-raw", "--dims", "2", "3", "4", "--states", arg("states.raw"), "-o", arg("out.hfv")}), 2,
               {"states.raw", "voxel 17", "state 7"});
  expect_no_output(at("out.hfv"));
}

TEST_F(CliRawErrors, MissingStatesFileExitsThree) {
  expect_error(run({"import-raw", "--dims", "2", "3", "4", "--states", arg("none.raw"), "-o", arg("out.hfv")}), 3,
               {"none.raw"});
  expect_no_output(at("out.hfv"));
}

using CliResultsTableErrors = Cli;

TEST_F(CliResultsTableErrors, NotJsonExitsTwoNamingTheFile) {
  write_text(at("bad.json"), "{ \"conf\": ");
  expect_error(run({"results-table", arg("bad.json"), "-o", arg("table.md")}), 2, {"bad.json", "not JSON"});
  expect_no_output(at("table.md"));
}

TEST_F(CliResultsTableErrors, MissingKeyExitsTwoNamingTheKey) {
  write_text(at("partial.json"), R"({"conf": "x.conf", "seconds": {"total": 1}})");
  expect_error(run({"results-table", arg("partial.json"), "-o", arg("table.md")}), 2, {"partial.json", "topology"});
  expect_no_output(at("table.md"));
}

// ---------------------------------------------------------------------------
// Unwritable outputs: exit 3, nothing written.

using CliOutputErrors = Cli;

TEST_F(CliOutputErrors, MissingOutputFolderExitsThree) {
  expect_error(run({"fill-fan", kBunnyMesh.string(), "-o", arg("no_dir/out.ply")}), 3, {"no_dir/out.ply"});
  EXPECT_FALSE(fs::exists(at("no_dir")));
}

TEST_F(CliOutputErrors, OutputFolderThatIsAFileExitsThree) {
  write_text(at("file"), "x");
  expect_error(run({"render", kBunnyMesh.string(), "--size", "64x64", "-o", arg("file/out.png")}), 3, {"file/out.png"});
  EXPECT_EQ(read_text(at("file")), "x");
  expect_no_output(at("out.png"));
}

TEST_F(CliOutputErrors, UnwritableVolumeOutputExitsThree) {
  expect_error(run({"synth", "sphere", "--voxel", "0.25", "--views", "6", "-o", arg("no_dir/v.hfv")}), 3,
               {"no_dir/v.hfv"});
}

TEST_F(CliOutputErrors, UnwritableRawOutputExitsThree) {
  run_ok({"synth", "sphere", "--voxel", "0.25", "--views", "6", "-o", arg("v.hfv")});
  expect_error(run({"export-raw", arg("v.hfv"), "--states", arg("no_dir/states.raw")}), 3, {"no_dir/states.raw"});
}

TEST_F(CliOutputErrors, UnwritableSliceFolderExitsThree) {
  run_ok({"synth", "sphere", "--voxel", "0.25", "--views", "6", "-o", arg("v.hfv")});
  write_text(at("file"), "x");
  expect_error(run({"slice", arg("v.hfv"), "--all", arg("file/slices")}), 3, {"file/slices"});
  EXPECT_EQ(read_text(at("file")), "x");
}

TEST_F(CliOutputErrors, UnwritableScanFolderExitsThree) {
  io::write_mesh_ply(tetrahedron(), at("tetra.ply"));
  write_text(at("file"), "x");
  expect_error(run({"scan-sim", arg("tetra.ply"), "--views", "2", "-o", arg("file/scans")}), 3, {"file/scans"});
}

// ---------------------------------------------------------------------------
// Bad option values: exit 2 naming the option, nothing written.

using CliBadOptions = Cli;

TEST_F(CliBadOptions, NegativeVoxelExitsTwoNamingTheOption) {
  expect_error(run({"synth", "torus", "-o", arg("v.hfv"), "--voxel", "-1"}), 2, {"--voxel", "-1"});
  expect_no_output(at("v.hfv"));
}

TEST_F(CliBadOptions, VoxelWithUnknownUnitExitsTwoNamingTheOption) {
  expect_error(run({"merge", kBunnyConf.string(), "-o", arg("v.hfv"), "--voxel", "3furlongs"}), 2,
               {"--voxel", "3furlongs"});
  expect_no_output(at("v.hfv"));
}

TEST_F(CliBadOptions, RampOutOfRangeExitsTwoNamingTheOption) {
  expect_error(run({"merge", kBunnyConf.string(), "-o", arg("v.hfv"), "--voxel", "3mm", "--ramp-voxels", "40"}), 2,
               {"--ramp-voxels", "40"});
  // 0 is out of [1, 16] too, not a silent "unset".
  expect_error(run({"merge", kBunnyConf.string(), "-o", arg("v.hfv"), "--voxel", "3mm", "--ramp-voxels", "0"}), 2,
               {"--ramp-voxels", "0"});
  expect_error(run({"reconstruct", kBunnyConf.string(), "-o", arg("r.ply"), "--ramp-voxels", "0"}), 2,
               {"--ramp-voxels", "0"});
  expect_no_output(at("v.hfv"));
  expect_no_output(at("r.ply"));
}

TEST_F(CliBadOptions, DeepBackNotALengthExitsTwoNamingTheOption) {
  expect_error(run({"merge", kBunnyConf.string(), "-o", arg("v.hfv"), "--voxel", "3mm", "--deep-back", "-1mm"}), 2,
               {"--deep-back", "-1mm"});
  expect_error(run({"reconstruct", kBunnyConf.string(), "-o", arg("r.ply"), "--deep-back", "deep"}), 2,
               {"--deep-back", "deep"});
  expect_no_output(at("v.hfv"));
  expect_no_output(at("r.ply"));
}

TEST_F(CliBadOptions, BoundsNotSixNumbersExitsTwoNamingTheOption) {
  expect_error(run({"merge", kBunnyConf.string(), "-o", arg("v.hfv"), "--voxel", "3mm", "--bounds", "0,0,0,1,1"}), 2,
               {"--bounds", "0,0,0,1,1"});
  expect_error(run({"merge", kBunnyConf.string(), "-o", arg("v.hfv"), "--voxel", "3mm", "--bounds", "0,0,0,1,-1,1"}), 2,
               {"--bounds", "min corner"});
  expect_no_output(at("v.hfv"));
}

// --bounds fixes the grid: a 6 x 4 x 2 cm box at 2 mm holds (30 or 31) x
// (20 or 21) x (10 or 11) voxels whatever the scans cover.
TEST_F(Cli, MergeWithBoundsUsesTheGivenBox) {
  run_ok({"merge", kBunnyConf.string(), "-o", arg("v.hfv"), "--voxel", "2mm", "--bounds",
          "-0.03,0.08,-0.01,0.03,0.12,0.01"});
  const Dims d = volume::read_volume(at("v.hfv")).dims();
  EXPECT_GE(d.x, 30);
  EXPECT_LE(d.x, 31);
  EXPECT_GE(d.y, 20);
  EXPECT_LE(d.y, 21);
  EXPECT_GE(d.z, 10);
  EXPECT_LE(d.z, 11);
}

class CliOpsOptions : public Cli {
 protected:
  void SetUp() override { run_ok({"synth", "sphere", "-o", arg("v.hfv"), "--voxel", "0.25", "--views", "6"}); }
};

TEST_F(CliOpsOptions, InvertedBoxExitsTwoNamingTheOption) {
  expect_error(run({"ops", arg("v.hfv"), "-o", arg("out.hfv"), "--ops", "erode:1", "--box", "5:1,0:1,0:1"}), 2,
               {"--box", "5:1,0:1,0:1"});
  expect_no_output(at("out.hfv"));
}

TEST_F(CliOpsOptions, BoxOutsideTheVolumeExitsTwoNamingTheOption) {
  expect_error(run({"ops", arg("v.hfv"), "-o", arg("out.hfv"), "--ops", "erode:1", "--box", "500:600,0:1,0:1"}), 2,
               {"--box", "500:600"});
  expect_no_output(at("out.hfv"));
}

TEST_F(CliOpsOptions, UnknownOperatorExitsTwoNamingTheOption) {
  expect_error(run({"ops", arg("v.hfv"), "-o", arg("out.hfv"), "--ops", "frobnicate:2"}), 2, {"--ops", "frobnicate"});
  expect_no_output(at("out.hfv"));
}

TEST_F(CliOpsOptions, RecipeFileReplaysStepsWithTheirBoxes) {
  write_text(at("r.txt"), "# two steps\nerode:1 box=2:6,1:7,0:8\ndilate:2\n");
  run_ok({"ops", arg("v.hfv"), "-o", arg("file.hfv"), "--recipe", arg("r.txt")});
  run_ok({"ops", arg("v.hfv"), "-o", arg("step1.hfv"), "--ops", "erode:1", "--box", "2:6,1:7,0:8"});
  run_ok({"ops", arg("step1.hfv"), "-o", arg("step2.hfv"), "--ops", "dilate:2"});
  EXPECT_EQ(read_text(at("file.hfv")), read_text(at("step2.hfv")));
}

TEST_F(CliOpsOptions, RecipeFileErrorsNameTheFileAndLine) {
  write_text(at("r.txt"), "erode:1\nfrobnicate:2\n");
  expect_error(run({"ops", arg("v.hfv"), "-o", arg("out.hfv"), "--recipe", arg("r.txt")}), 2,
               {"r.txt:2", "frobnicate"});
  write_text(at("b.txt"), "erode:1 box=1:2\n");
  expect_error(run({"ops", arg("v.hfv"), "-o", arg("out.hfv"), "--recipe", arg("b.txt")}), 2, {"b.txt:1", "box"});
  expect_error(run({"ops", arg("v.hfv"), "-o", arg("out.hfv"), "--recipe", arg("r.txt"), "--ops", "erode"}), 2,
               {"--ops", "--recipe"});
  expect_error(run({"ops", arg("v.hfv"), "-o", arg("out.hfv")}), 2, {"--ops", "--recipe"});
  expect_error(run({"ops", arg("v.hfv"), "-o", arg("out.hfv"), "--recipe", arg("missing.txt")}), 3, {"missing.txt"});
  expect_no_output(at("out.hfv"));
}

#if HOLEFILL_WITH_VIEWER
TEST_F(CliOpsOptions, ViewRefusesBadOptionsBeforeServing) {
  expect_error(run({"view", arg("v.hfv"), "--port", "70000"}), 2, {"--port", "70000"});
  expect_error(run({"view", arg("missing.hfv")}), 3, {"missing.hfv"});
  expect_error(run({"view", arg("v.hfv"), "--voxel", "1mm"}), 2, {"--voxel"});
}
#endif

TEST_F(CliOpsOptions, ToleranceOutOfRangeExitsTwoNamingTheOption) {
  expect_error(run({"ops", arg("v.hfv"), "-o", arg("out.hfv"), "--ops", "expand:1", "--tolerance", "120"}), 2,
               {"--tolerance", "120"});
  expect_no_output(at("out.hfv"));
}

TEST_F(CliOpsOptions, UnknownFillExitsTwoNamingTheOption) {
  expect_error(run({"extract", arg("v.hfv"), "-o", arg("out.ply"), "--fill", "magic"}), 2, {"--fill", "magic"});
  expect_no_output(at("out.ply"));
}

TEST_F(CliOpsOptions, UnknownAxisExitsTwoNamingTheOption) {
  expect_error(run({"slice", arg("v.hfv"), "--axis", "w", "--index", "0", "-o", arg("out.png")}), 2, {"--axis", "'w'"});
  expect_no_output(at("out.png"));
}

TEST_F(CliOpsOptions, SliceIndexOutOfRangeExitsTwoNamingTheIndex) {
  expect_error(run({"slice", arg("v.hfv"), "--index", "999", "-o", arg("out.png")}), 2, {"index 999"});
  expect_no_output(at("out.png"));
}

TEST_F(CliBadOptions, RenderSizeOutOfRangeExitsTwoNamingTheOption) {
  expect_error(run({"render", kBunnyMesh.string(), "-o", arg("out.png"), "--size", "8x8"}), 2, {"--size", "8x8"});
  expect_no_output(at("out.png"));
}

TEST_F(CliBadOptions, RenderElevationOutOfRangeExitsTwoNamingTheOption) {
  expect_error(run({"render", kBunnyMesh.string(), "-o", arg("out.png"), "--view", "0,95"}), 2, {"--view", "0,95"});
  expect_no_output(at("out.png"));
}

TEST_F(CliBadOptions, UnknownMeshExtensionExitsTwoNamingTheOutput) {
  expect_error(run({"fill-fan", kBunnyMesh.string(), "-o", arg("out.xyz")}), 2,
               {"out.xyz: unknown mesh file extension '.xyz' (use .ply, .obj, .off or .stl)"});
  expect_no_output(at("out.xyz"));
}

TEST_F(CliBadOptions, UnknownShapeExitsTwoNamingTheShape) {
  expect_error(run({"synth", "cube", "-o", arg("v.hfv")}), 2, {"cube"});
  expect_no_output(at("v.hfv"));
}

TEST_F(CliBadOptions, ScanViewsOutOfRangeExitsTwoNamingTheOption) {
  expect_error(run({"scan-sim", kBunnyMesh.string(), "-o", arg("scans"), "--views", "0"}), 2, {"--views", "0"});
  EXPECT_FALSE(fs::exists(at("scans")));
}

TEST_F(CliBadOptions, ReconstructUnknownFillExitsTwoNamingTheOption) {
  expect_error(run({"reconstruct", kBunnyConf.string(), "-o", arg("out.ply"), "--voxel", "3mm", "--fill", "glue"}), 2,
               {"--fill", "glue"});
  expect_no_output(at("out.ply"));
}

TEST_F(CliBadOptions, ReconstructUnknownOperatorExitsTwoNamingTheOption) {
  expect_error(
      run({"reconstruct", kBunnyConf.string(), "-o", arg("out.ply"), "--voxel", "3mm", "--ops", "frobnicate:2"}), 2,
      {"--ops", "frobnicate"});
  expect_no_output(at("out.ply"));
}

TEST_F(CliBadOptions, ReconstructNegativeVoxelExitsTwoNamingTheOption) {
  expect_error(run({"reconstruct", kBunnyConf.string(), "-o", arg("out.ply"), "--voxel", "-1"}), 2, {"--voxel", "-1"});
  expect_no_output(at("out.ply"));
}

TEST_F(CliBadOptions, ImportRawDimsOutOfRangeExitsTwoNamingTheOption) {
  write_text(at("states.raw"), std::string(4, '\1'));
  expect_error(run({"import-raw", "--dims", "2", "2", "0", "--states", arg("states.raw"), "-o", arg("v.hfv")}), 2,
               {"--dims", "0"});
  expect_no_output(at("v.hfv"));
}

// ---------------------------------------------------------------------------
// A failed command leaves an existing output exactly as it was.

using CliNoPartialOutput = Cli;

TEST_F(CliNoPartialOutput, FailedFillFanLeavesExistingMeshUntouched) {
  write_text(at("out.ply"), "previous result");
  write_text(at("cut.ply"), std::string(kAsciiTetraHeader) + kAsciiTetraVertices + "3 0 2 1\n");
  expect_error(run({"fill-fan", arg("cut.ply"), "-o", arg("out.ply")}), 2, {"cut.ply"});
  EXPECT_EQ(read_text(at("out.ply")), "previous result");
  expect_no_output(at("no_other_output"));
}

TEST_F(CliNoPartialOutput, FailedOpsLeavesExistingVolumeUntouched) {
  run_ok({"synth", "sphere", "-o", arg("v.hfv"), "--voxel", "0.25", "--views", "6"});
  write_text(at("out.hfv"), "previous result");
  expect_error(run({"ops", arg("v.hfv"), "-o", arg("out.hfv"), "--ops", "erode:1", "--box", "0:1,0:1"}), 2, {"--box"});
  EXPECT_EQ(read_text(at("out.hfv")), "previous result");
  expect_no_output(at("no_other_output"));
}

TEST_F(CliNoPartialOutput, FailedResultsTableLeavesExistingTableUntouched) {
  // The first input is complete, the second lacks its timings: the table
  // must not be written with one row.
  const json good = {{"conf", "a/bun.conf"},
                     {"voxel_m", 0.003},
                     {"recipe", "none"},
                     {"fill", "vrip"},
                     {"topology",
                      {{"vertices", 10},
                       {"faces", 16},
                       {"components", 1},
                       {"boundary_loops", 0},
                       {"genus", 0},
                       {"largest_component_genus", 0}}},
                     {"seconds", {{"total", 1.5}}},
                     {"peak_rss_mb", 12.0}};
  json bad = good;
  bad.erase("seconds");
  write_text(at("good.json"), good.dump());
  write_text(at("bad.json"), bad.dump());
  write_text(at("table.md"), "previous table");
  expect_error(run({"results-table", arg("good.json"), arg("bad.json"), "-o", arg("table.md")}), 2,
               {"bad.json", "seconds"});
  EXPECT_EQ(read_text(at("table.md")), "previous table");
  expect_no_output(at("no_other_output"));
}

TEST_F(CliNoPartialOutput, FailedRawExportLeavesExistingFilesUntouched) {
  write_text(at("states.raw"), "previous states");
  expect_error(run({"export-raw", arg("no_such.hfv"), "--states", arg("states.raw")}), 3, {"no_such.hfv"});
  EXPECT_EQ(read_text(at("states.raw")), "previous states");
}

// ---------------------------------------------------------------------------
// Happy paths on the bundled bunny mesh.

using CliMesh = Cli;

TEST_F(CliMesh, StatsJsonOnBunnyHasTheDocumentedKeysAndValues) {
  const RunResult r = run_ok({"stats", kBunnyMesh.string(), "--json"});
  const json j = parse_json(r);
  for (const char* key :
       {"vertices", "isolated_vertices", "edges", "faces", "components", "boundary_loops", "boundary_edges",
        "nonmanifold_edges", "nonmanifold_vertices", "degenerate_faces", "duplicate_faces", "euler", "manifold",
        "closed", "genus", "largest_component_genus", "largest_component_faces"})
    EXPECT_TRUE(j.contains(key)) << key;
  // The zippered Stanford bunny: 35947 vertices, 69451 faces, one piece
  // with five holes in its base, genus 0.
  EXPECT_EQ(j.value("vertices", 0) + j.value("isolated_vertices", 0), 35947);
  EXPECT_EQ(j.value("faces", 0), 69451);
  EXPECT_EQ(j.value("boundary_loops", 0), 5);
  EXPECT_EQ(j.value("components", 0), 1);
  EXPECT_EQ(j.value("genus", -1), 0);
  EXPECT_EQ(j.value("manifold", false), true);
  EXPECT_EQ(j.value("closed", true), false);
  expect_report_json(j, mesh::topology_report(io::read_mesh(kBunnyMesh)));
}

TEST_F(CliMesh, StatsTableOnBunnyShowsFacesAndGenus) {
  const RunResult r = run_ok({"stats", kBunnyMesh.string()});
  EXPECT_NE(r.out.find("Faces"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("69451"), std::string::npos) << r.out;
  std::istringstream lines(r.out);
  std::string line;
  bool found = false;
  while (std::getline(lines, line))
    if (line.starts_with("Genus ")) {
      found = true;
      EXPECT_TRUE(line.ends_with(" 0")) << line;
    }
  EXPECT_TRUE(found) << r.out;
}

// The same mesh as OBJ, OFF, binary and ascii STL gives the same report as
// the PLY (STL by welding its corners). Also fill-fan's and extract's
// outputs in each format.
TEST_F(CliMesh, StatsGivesTheSameReportForEveryMeshFormat) {
  const json expected = parse_json(run_ok({"stats", kBunnyMesh.string(), "--json"}));
  const Mesh bunny = io::read_mesh(kBunnyMesh);
  io::write_mesh(bunny, at("bunny.obj"));
  io::write_mesh(bunny, at("bunny.OFF"));
  io::write_mesh(bunny, at("bunny.stl"));
  io::write_mesh(bunny, at("bunny_ascii.stl"), {.stl_ascii = true});
  for (const std::string name : {"bunny.obj", "bunny.OFF", "bunny.stl", "bunny_ascii.stl"}) {
    json j = parse_json(run_ok({"stats", arg(name), "--json"}));
    // STL has no vertex list: the 1113 vertices no face of the bunny uses
    // are not in it.
    if (name.ends_with(".stl")) {
      EXPECT_EQ(j.value("isolated_vertices", -1), 0) << name;
      j["isolated_vertices"] = expected["isolated_vertices"];
    }
    EXPECT_EQ(j, expected) << name;
  }
}

TEST_F(CliMesh, FillFanAndExtractWriteEveryMeshFormat) {
  for (const char* name : {"closed.obj", "closed.off", "closed.stl"}) {
    run_ok({"fill-fan", kBunnyMesh.string(), "-o", arg(name)});
    EXPECT_TRUE(mesh::topology_report(io::read_mesh(at(name))).is_closed) << name;
  }
  run_ok({"synth", "torus", "-o", arg("t.hfv")});
  for (const char* name : {"t.obj", "t.off", "t.STL"}) {
    const json j = parse_json(run_ok({"extract", arg("t.hfv"), "-o", arg(name), "--json"}));
    EXPECT_EQ(j.value("genus", -1), 1) << name;
    EXPECT_EQ(mesh::topology_report(io::read_mesh(at(name))).genus, 1) << name;
  }
}

TEST_F(CliMesh, BadObjExitsTwoNamingTheFileAndLine) {
  std::ofstream(at("bad.obj")) << "v 0 0 0\nv 1 0 0\nf 1 2 3\n";
  expect_error(run({"stats", arg("bad.obj")}), 2, {"bad.obj:3: face vertex index 3 > vertex count 2"});
}

// A hand-made VRIP volume: import-vri writes the .hfv, and every volume
// command takes the .vri itself.
TEST_F(CliMesh, ImportVriAndVolumeCommandsReadVripVolumes) {
  // 3 x 1 x 1: EMPTY, SEEN on the surface (value 32768, weight 255), UNSEEN.
  const unsigned char vri[] = {0,    0,    0,    3,    0, 0,    0, 1,  0, 0, 0, 1,
                               0,    0,    0,    2,    0, 0,    0, 0,               // dims, axis, flip
                               0,    0,    0,    0,    0, 0,    0, 0,  0, 0, 0, 0,  // origin
                               0x3F, 0x80, 0,    0,                                 // resolution 1 m
                               0,    0,    0,    8,    0, 0,    0, 12,              // run, element bytes
                               0,    1,    0,    0,    0, 0,                        // 1 x EMPTY
                               0,    1,    0x80, 0,    0, 0xFF,                     // 1 x SEEN
                               0,    1,    0xFF, 0xFF, 0, 0,                        // 1 x UNSEEN
                               0xFF, 0xFF};
  std::ofstream(at("v.vri"), std::ios::binary).write(reinterpret_cast<const char*>(vri), sizeof vri);
  const RunResult r = run_ok({"import-vri", arg("v.vri"), "-o", arg("v.hfv")});
  EXPECT_NE(r.out.find("3 x 1 x 1 voxels of 1000 mm, 1 EMPTY, 1 UNSEEN, 1 SEEN"), std::string::npos) << r.out;
  const volume::Volume vol = volume::read_volume(at("v.hfv"));
  std::vector<volume::Element> line(3);
  vol.read_line(0, 0, line);
  EXPECT_EQ(line[1], volume::Element::seen(0.0f, 1.0f, {}));
  const RunResult info = run_ok({"info", arg("v.vri")});
  EXPECT_NE(info.out.find("SEEN        1"), std::string::npos) << info.out;
  // Damaged: the last byte of the end code missing.
  std::ofstream(at("cut.vri"), std::ios::binary).write(reinterpret_cast<const char*>(vri), sizeof vri - 1);
  expect_error(run({"import-vri", arg("cut.vri"), "-o", arg("cut.hfv")}), 2,
               {"cut.vri: byte 62: line y=0 z=0: truncated: no run code (the file ends)"});
  expect_no_output(at("cut.hfv"));
  expect_error(run({"import-vri", arg("v.vri"), "-o", arg("v.ply")}), 2, {"-o", "v.ply", ".hfv"});
}

TEST_F(CliMesh, FillFanClosesTheBunny) {
  const RunResult r = run_ok({"fill-fan", kBunnyMesh.string(), "-o", arg("closed.ply"), "--json"});
  const json j = parse_json(r);
  EXPECT_EQ(j["before"].value("boundary_loops", 0), 5);
  EXPECT_EQ(j["after"].value("closed", false), true);
  EXPECT_EQ(j["after"].value("boundary_loops", -1), 0);
  EXPECT_EQ(j["fill"].value("filled_holes", 0), 5);

  const mesh::TopologyReport report = mesh::topology_report(io::read_mesh(at("closed.ply")));
  EXPECT_TRUE(report.is_closed);
  EXPECT_TRUE(report.is_manifold);
  EXPECT_EQ(report.boundary_loops, 0u);
  ASSERT_TRUE(report.genus.has_value());
  EXPECT_EQ(*report.genus, 0);
  expect_report_json(j["after"], report);

  // And `stats` agrees on the written file.
  const json stats = parse_json(run_ok({"stats", arg("closed.ply"), "--json"}));
  EXPECT_EQ(stats.value("closed", false), true);
  EXPECT_EQ(stats.value("boundary_loops", -1), 0);
}

TEST_F(CliMesh, FillFanWritesObjByExtension) {
  run_ok({"fill-fan", kBunnyMesh.string(), "-o", arg("closed.obj")});
  // As many "f" lines as the closed mesh has faces, and 1-based indices.
  const std::string text = read_text(at("closed.obj"));
  std::istringstream lines(text);
  std::string line;
  std::size_t vertices = 0, faces = 0;
  while (std::getline(lines, line)) {
    if (line.starts_with("v ")) ++vertices;
    if (line.starts_with("f ")) ++faces;
  }
  run_ok({"fill-fan", kBunnyMesh.string(), "-o", arg("closed.ply")});
  const Mesh ply = io::read_mesh(at("closed.ply"));
  EXPECT_EQ(vertices, ply.vertex_count());
  EXPECT_EQ(faces, ply.face_count());
}

TEST_F(CliMesh, RenderWritesPngOfTheRequestedSize) {
  run_ok({"render", kBunnyMesh.string(), "-o", arg("bunny.png"), "--size", "320x200", "--view", "45,10"});
  const auto size = png_size(at("bunny.png"));
  ASSERT_TRUE(size.has_value());
  EXPECT_EQ(size->first, 320u);
  EXPECT_EQ(size->second, 200u);
  expect_no_output(at("no_other_output"));
}

TEST_F(CliMesh, RenderDefaultsTo800By800) {
  run_ok({"render", kBunnyMesh.string(), "-o", arg("bunny.png"), "--no-boundary", "--caption", ""});
  const auto size = png_size(at("bunny.png"));
  ASSERT_TRUE(size.has_value());
  EXPECT_EQ(*size, (std::pair<std::uint32_t, std::uint32_t>{800, 800}));
}

// ---------------------------------------------------------------------------
// Volumes: synth, info, ops, extract, slice, raw import/export.

using CliVolume = Cli;

TEST_F(CliVolume, SynthInfoOpsExtractTorusIsClosedGenusOne) {
  run_ok({"synth", "torus", "-o", arg("torus.hfv"), "--voxel", "0.05", "--views", "26"});
  const volume::Volume vol = volume::read_volume(at("torus.hfv"));
  const volume::VolumeStats stats = volume::volume_stats(vol);

  const json info = parse_json(run_ok({"info", arg("torus.hfv"), "--json"}));
  EXPECT_EQ(info["dims"], json({vol.dims().x, vol.dims().y, vol.dims().z}));
  EXPECT_DOUBLE_EQ(info.value("voxel_size_m", 0.0), vol.voxel_size_m());
  EXPECT_EQ(info["voxels"].value("empty", -1), stats.empty);
  EXPECT_EQ(info["voxels"].value("unseen", -1), stats.unseen);
  EXPECT_EQ(info["voxels"].value("seen", -1), stats.seen);
  EXPECT_EQ(stats.empty + stats.unseen + stats.seen, vol.dims().count());
  EXPECT_GT(stats.seen, 0);
  EXPECT_EQ(info.value("file_bytes", 0u), fs::file_size(at("torus.hfv")));

  const RunResult ops = run_ok({"ops", arg("torus.hfv"), "-o", arg("ops.hfv"), "--ops", "erode:1,dilate:1"});
  EXPECT_NE(ops.out.find("total"), std::string::npos) << ops.out;
  EXPECT_EQ(volume::read_volume(at("ops.hfv")).dims(), vol.dims());

  const json report =
      parse_json(run_ok({"extract", arg("ops.hfv"), "-o", arg("torus.ply"), "--fill", "vrip", "--json"}));
  EXPECT_EQ(report.value("closed", false), true);
  EXPECT_EQ(report.value("genus", -1), 1);
  EXPECT_EQ(report.value("components", 0), 1);
  const mesh::TopologyReport written = mesh::topology_report(io::read_mesh(at("torus.ply")));
  EXPECT_TRUE(written.is_closed);
  ASSERT_TRUE(written.genus.has_value());
  EXPECT_EQ(*written.genus, 1);
  expect_report_json(report, written);
}

TEST_F(CliVolume, InfoTextNamesTheStates) {
  run_ok({"synth", "sphere", "-o", arg("v.hfv"), "--voxel", "0.25", "--views", "6"});
  const RunResult r = run_ok({"info", arg("v.hfv")});
  for (const char* word : {"dims", "EMPTY", "UNSEEN", "SEEN", "runs"})
    EXPECT_NE(r.out.find(word), std::string::npos) << word << " not in:\n" << r.out;
}

#if HOLEFILL_WITH_VDB
// export-vdb then import-vdb: the bunny's volume comes back voxel for voxel,
// and `info` says the same of both files but for their names and sizes.
TEST_F(CliVolume, ExportVdbThenImportVdbGivesTheSameVolume) {
  run_ok({"merge", kBunnyConf.string(), "-o", arg("bunny.hfv"), "--voxel", "2mm"});
  const RunResult exported = run_ok({"export-vdb", arg("bunny.hfv"), "-o", arg("bunny.vdb")});
  EXPECT_NE(exported.out.find("bunny.vdb: "), std::string::npos) << exported.out;
  const RunResult imported = run_ok({"import-vdb", arg("bunny.vdb"), "-o", arg("back.hfv")});
  EXPECT_NE(imported.out.find("back.hfv: "), std::string::npos) << imported.out;

  // The voxels round-trip; the merge's evidence masks are holefill's own
  // and stay behind (vdb.h).
  json original = parse_json(run_ok({"info", arg("bunny.hfv"), "--json"}));
  json back = parse_json(run_ok({"info", arg("back.hfv"), "--json"}));
  EXPECT_GT(original["evidence"].value("weak_voxels", 0), 0);
  EXPECT_TRUE(back["evidence"]["weak_voxels"].is_null());
  for (json* j : {&original, &back}) {
    j->erase("file");
    j->erase("file_bytes");
    j->erase("evidence");
  }
  EXPECT_EQ(back, original);
  EXPECT_GT(original["voxels"].value("seen", 0), 0);
  // The text too, without its first line (the file) and "on disk".
  auto body = [](std::string text) {
    text = text.substr(text.find('\n') + 1);
    return text.substr(0, text.find("  on disk"));
  };
  EXPECT_EQ(body(run_ok({"info", arg("back.hfv")}).out), body(run_ok({"info", arg("bunny.hfv")}).out));

  const volume::Volume a = volume::read_volume(at("bunny.hfv")), b = volume::read_volume(at("back.hfv"));
  ASSERT_EQ(a.dims(), b.dims());
  EXPECT_EQ(a.voxel_size_m(), b.voxel_size_m());
  EXPECT_EQ(a.origin_m(), b.origin_m());
  int differing_lines = 0;
  for (int z = 0; z < a.dims().z; ++z)
    for (int y = 0; y < a.dims().y; ++y) differing_lines += !(a.encoded_line(y, z) == b.encoded_line(y, z));
  EXPECT_EQ(differing_lines, 0);
  volume::Volume without_evidence = a;
  without_evidence.set_evidence({});
  volume::write_volume(without_evidence, at("plain.hfv"));
  EXPECT_TRUE(read_text(at("back.hfv")) == read_text(at("plain.hfv"))) << "the .hfv files differ";

  // zlib and half floats: the states still come back exactly.
  run_ok({"export-vdb", arg("bunny.hfv"), "-o", arg("half.vdb"), "--compression", "zip", "--half"});
  run_ok({"import-vdb", arg("half.vdb"), "-o", arg("half.hfv")});
  json half = parse_json(run_ok({"info", arg("half.hfv"), "--json"}));
  EXPECT_EQ(half["voxels"], original["voxels"]);
}

TEST_F(CliVolume, VdbErrorsNameTheFileAndTheOption) {
  write_text(at("text.vdb"), "not a vdb\n");
  expect_error(run({"import-vdb", arg("text.vdb"), "-o", arg("v.hfv")}), 2, {"text.vdb: not a VDB file"});
  expect_no_output(at("v.hfv"));
  run_ok({"synth", "sphere", "-o", arg("s.hfv"), "--voxel", "0.25", "--views", "6"});
  run_ok({"export-vdb", arg("s.hfv"), "-o", arg("s.vdb")});
  const std::string bytes = read_text(at("s.vdb"));
  write_text(at("cut.vdb"), bytes.substr(0, bytes.size() / 2));
  expect_error(run({"import-vdb", arg("cut.vdb"), "-o", arg("v.hfv")}), 2, {"cut.vdb: byte ", "truncated"});
  expect_no_output(at("v.hfv"));
  expect_error(run({"import-vdb", arg("missing.vdb"), "-o", arg("v.hfv")}), 3, {"missing.vdb"});
  expect_error(run({"import-vdb", arg("s.vdb"), "-o", arg("v.vdb")}), 2, {"-o", "v.vdb", ".hfv"});
  expect_error(run({"export-vdb", arg("s.hfv"), "-o", arg("v.ply")}), 2, {"-o", "v.ply", ".vdb"});
  expect_no_output(at("v.ply"));
  expect_error(run({"export-vdb", arg("s.hfv"), "-o", arg("v.vdb"), "--compression", "lzma"}), 2,
               {"--compression: 'lzma' is not one of blosc, zip, none"});
  expect_error(run({"import-vdb", arg("s.vdb"), "-o", arg("v.hfv"), "--max-memory", "1kB"}), 6,
               {"s.vdb", "--max-memory"});
}
#endif

TEST_F(CliVolume, OpsInABoxChangesNoVoxelOutsideIt) {
  run_ok({"synth", "torus", "-o", arg("torus.hfv"), "--voxel", "0.1", "--views", "6", "--noise", "0.3"});
  const Box box{0, 12, 0, 30, 3, 9};
  run_ok(
      {"ops", arg("torus.hfv"), "-o", arg("ops.hfv"), "--ops", "erode:2,dilate:1,expand:1", "--box", "0:12,0:30,3:9"});
  const volume::Volume before = volume::read_volume(at("torus.hfv"));
  const volume::Volume after = volume::read_volume(at("ops.hfv"));
  ASSERT_EQ(before.dims(), after.dims());
  const volume::DenseArrays a = volume::to_dense(before), b = volume::to_dense(after);
  const Dims d = before.dims();
  std::int64_t changed_inside = 0, changed_outside = 0;
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y)
      for (int x = 0; x < d.x; ++x) {
        const std::size_t i = static_cast<std::size_t>(x + d.x * (y + std::int64_t{d.y} * z));
        const bool differs =
            a.states[i] != b.states[i] || a.distance_voxels[i] != b.distance_voxels[i] || a.weight[i] != b.weight[i];
        (box.contains(x, y, z) ? changed_inside : changed_outside) += differs ? 1 : 0;
      }
  EXPECT_EQ(changed_outside, 0);
  EXPECT_GT(changed_inside, 0);
}

TEST_F(CliVolume, SliceWritesPngOfTheSliceLayout) {
  run_ok({"synth", "sphere", "-o", arg("v.hfv"), "--voxel", "0.2", "--views", "6"});
  const Dims d = volume::read_volume(at("v.hfv")).dims();
  run_ok({"slice", arg("v.hfv"), "--axis", "z", "--index", std::to_string(d.z / 2), "--scale", "4", "--no-legend", "-o",
          arg("mid.png")});
  const auto size = png_size(at("mid.png"));
  ASSERT_TRUE(size.has_value());
  EXPECT_EQ(size->first, static_cast<std::uint32_t>(d.x * 4));
  EXPECT_EQ(size->second, static_cast<std::uint32_t>(d.y * 4));
}

TEST_F(CliVolume, SliceAllWritesOnePngPerIndex) {
  run_ok({"synth", "sphere", "-o", arg("v.hfv"), "--voxel", "0.25", "--views", "6"});
  const Dims d = volume::read_volume(at("v.hfv")).dims();
  run_ok({"slice", arg("v.hfv"), "--axis", "x", "--view", "weights", "--scale", "2", "--all", arg("slices")});
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(at("slices"))) {
    names.insert(entry.path().filename().string());
    const auto size = png_size(entry.path());
    ASSERT_TRUE(size.has_value()) << entry.path();
    EXPECT_EQ(size->first, static_cast<std::uint32_t>(d.y * 2)) << entry.path();
  }
  std::set<std::string> expected;
  for (int i = 0; i < d.x; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "slice_x_%04d.png", i);
    expected.insert(name);
  }
  EXPECT_EQ(names, expected);
}

TEST_F(CliVolume, ImportExportRawRoundTripIsByteIdentical) {
  // Values already on the quantisation grid, so import is exact.
  const Dims d{7, 5, 4};
  const auto n = static_cast<std::size_t>(d.count());
  std::vector<std::uint8_t> states(n);
  std::vector<float> distance(n, 0.0f), weight(n, 0.0f), normals(3 * n, 0.0f);
  std::mt19937 rng(42);
  for (std::size_t i = 0; i < n; ++i) {
    states[i] = static_cast<std::uint8_t>(rng() % 3);
    if (states[i] != 2) continue;
    distance[i] = static_cast<float>(static_cast<int>(rng() % 8192) - 4096) / 1024.0f;
    weight[i] = static_cast<float>(rng() % 4096) / 256.0f;
    for (int c = 0; c < 3; ++c) normals[3 * i + c] = static_cast<float>(static_cast<int>(rng() % 255) - 127) / 127.0f;
  }
  auto write_raw = [&](const fs::path& path, const void* data, std::size_t bytes) {
    write_text(path, std::string_view(static_cast<const char*>(data), bytes));
  };
  write_raw(at("s.raw"), states.data(), states.size());
  write_raw(at("d.raw"), distance.data(), distance.size() * 4);
  write_raw(at("w.raw"), weight.data(), weight.size() * 4);
  write_raw(at("n.raw"), normals.data(), normals.size() * 4);

  run_ok({"import-raw", "--dims", "7", "5", "4", "--states", arg("s.raw"), "--distance", arg("d.raw"), "--weight",
          arg("w.raw"), "--normals", arg("n.raw"), "--voxel", "2mm", "--origin", "0.5,-1,2", "-o", arg("v.hfv")});
  const volume::Volume vol = volume::read_volume(at("v.hfv"));
  EXPECT_EQ(vol.dims(), d);
  EXPECT_DOUBLE_EQ(vol.voxel_size_m(), 0.002);
  EXPECT_EQ(vol.origin_m(), (std::array<double, 3>{0.5, -1, 2}));

  run_ok({"export-raw", arg("v.hfv"), "--states", arg("s2.raw"), "--distance", arg("d2.raw"), "--weight", arg("w2.raw"),
          "--normals", arg("n2.raw")});
  for (const char* name : {"s", "d", "w", "n"}) {
    const std::string a = read_text(at(std::string(name) + ".raw"));
    const std::string b = read_text(at(std::string(name) + "2.raw"));
    EXPECT_EQ(a.size(), b.size()) << name;
    EXPECT_TRUE(a == b) << name << ".raw differs after import-raw then export-raw";
  }
}

TEST_F(CliVolume, ExportImportOfASynthVolumeReproducesIt) {
  run_ok({"synth", "double-torus", "-o", arg("v.hfv"), "--voxel", "0.1", "--views", "6"});
  run_ok({"export-raw", arg("v.hfv"), "--states", arg("s.raw"), "--distance", arg("d.raw"), "--weight", arg("w.raw"),
          "--normals", arg("n.raw")});
  const volume::Volume vol = volume::read_volume(at("v.hfv"));
  const Dims d = vol.dims();
  const auto& o = vol.origin_m();
  char origin[128];
  std::snprintf(origin, sizeof origin, "%.17g,%.17g,%.17g", o[0], o[1], o[2]);
  char voxel[64];
  std::snprintf(voxel, sizeof voxel, "%.17g", vol.voxel_size_m());
  run_ok({"import-raw", "--dims", std::to_string(d.x), std::to_string(d.y), std::to_string(d.z), "--states",
          arg("s.raw"), "--distance", arg("d.raw"), "--weight", arg("w.raw"), "--normals", arg("n.raw"), "--voxel",
          voxel, "--origin", origin, "-o", arg("back.hfv")});
  const volume::Volume back = volume::read_volume(at("back.hfv"));
  EXPECT_EQ(back.dims(), d);
  EXPECT_EQ(back.voxel_size_m(), vol.voxel_size_m());
  EXPECT_EQ(back.origin_m(), vol.origin_m());
  const volume::DenseArrays a = volume::to_dense(vol), b = volume::to_dense(back);
  EXPECT_TRUE(a.states == b.states);
  EXPECT_TRUE(a.distance_voxels == b.distance_voxels);
  EXPECT_TRUE(a.weight == b.weight);
  EXPECT_TRUE(a.normals == b.normals);
  EXPECT_TRUE(read_text(at("v.hfv")) == read_text(at("back.hfv"))) << "the .hfv files differ";
}

// ---------------------------------------------------------------------------
// Scans: the virtual scanner, merge, extract; reconstruct and its table.

using CliScans = Cli;

TEST_F(CliScans, ScanSimMergeExtractOfASphereIsClosedGenusZero) {
  run_ok({"synth", "sphere", "-o", arg("sphere.hfv"), "--voxel", "0.1", "--views", "26"});
  run_ok({"extract", arg("sphere.hfv"), "-o", arg("sphere.ply")});
  const RunResult sim =
      run_ok({"scan-sim", arg("sphere.ply"), "-o", arg("scans"), "--views", "6", "--spacing", "0.02"});
  EXPECT_TRUE(fs::exists(at("scans/scans.conf")));
  std::size_t scan_files = 0;
  for (const auto& entry : fs::directory_iterator(at("scans")))
    if (entry.path().extension() == ".ply") ++scan_files;
  EXPECT_EQ(scan_files, 6u);

  const RunResult merge = run_ok({"merge", arg("scans/scans.conf"), "-o", arg("merged.hfv"), "--voxel", "0.05"});
  EXPECT_NE(merge.out.find("6 scans"), std::string::npos) << merge.out;
  const volume::VolumeStats stats = volume::volume_stats(volume::read_volume(at("merged.hfv")));
  EXPECT_GT(stats.seen, 0);
  EXPECT_GT(stats.empty, 0);

  const json report = parse_json(run_ok({"extract", arg("merged.hfv"), "-o", arg("merged.ply"), "--json"}));
  EXPECT_EQ(report.value("closed", false), true);
  EXPECT_EQ(report.value("genus", -1), 0);
  const mesh::TopologyReport written = mesh::topology_report(io::read_mesh(at("merged.ply")));
  EXPECT_TRUE(written.is_closed);
  ASSERT_TRUE(written.genus.has_value());
  EXPECT_EQ(*written.genus, 0);
  EXPECT_EQ(written.largest_component_genus.value_or(-1), 0);
}

// A statue's case: a cylinder standing on a turntable. No scan holds a
// point below the table's top (the cylinder's lowest y), the bottom face
// returns nothing, and the turntable layout has no bottom view.
TEST_F(CliScans, ScanSimOnATurntableSeesNothingBelowTheTable) {
  run_ok({"synth", "cylinder", "-o", arg("cyl.hfv"), "--voxel", "0.001", "--scale", "0.02"});
  run_ok({"extract", arg("cyl.hfv"), "-o", arg("cyl.ply")});
  const Mesh cylinder = io::read_mesh(at("cyl.ply"));
  const auto [lo, hi] = bounding_box(cylinder.positions);
  run_ok({"scan-sim", arg("cyl.ply"), "-o", arg("scans"), "--views", "8", "--layout", "turntable", "--turntable", "0",
          "--spacing", "0.5mm"});
  const std::vector<scan::ConfEntry> entries = scan::read_conf(at("scans/scans.conf"));
  ASSERT_EQ(entries.size(), 8u);
  std::size_t points = 0, bottom = 0;
  for (const scan::ConfEntry& e : entries) {
    EXPECT_GT(e.to_world.direction_to_world({0, 0, 1}).y, -1e-3f) << e.file << " looks up";
    for (const Vec3f& p : scan::read_range_scan(e.file).points) {
      const Vec3f w = e.to_world.to_world(p);
      ASSERT_GE(w.y, lo.y - 1e-6f) << e.file;
      bottom += w.y < lo.y + 1e-5f && std::hypot(w.x, w.z) < 0.5f * (hi.x - lo.x) - 2e-3f;
      ++points;
    }
  }
  EXPECT_GT(points, 10000u);
  EXPECT_EQ(bottom, 0u);
  for (const char* bad :
       {"--turntable=nan", "--turntable=inf", "--turntable=-inf", "--turntable=2mmm", "--turntable=abc"})
    expect_error(run({"scan-sim", arg("cyl.ply"), "-o", arg("bad"), bad}), 2, {"--turntable"});
  expect_error(run({"scan-sim", arg("cyl.ply"), "-o", arg("bad"), "--layout", "turntable", "--elevation", "90"}), 2,
               {"--elevation"});
  expect_error(run({"scan-sim", arg("cyl.ply"), "-o", arg("bad"), "--elevation", "10"}), 2, {"--elevation"});
  EXPECT_FALSE(fs::exists(at("bad")));
  // A raised table and ring views looking down are accepted.
  run_ok({"scan-sim", arg("cyl.ply"), "-o", arg("raised"), "--views", "6", "--layout", "turntable", "--turntable=-1mm",
          "--elevation", "15", "--spacing", "1mm"});
}

// The zippered bunny is open at its base: scan-sim says so, naming the
// file and the loops; a closed mesh gets no note.
TEST_F(CliScans, ScanSimNotesAnOpenMesh) {
  const RunResult open =
      run_ok({"scan-sim", kBunnyMesh.string(), "-o", arg("open"), "--views", "1", "--spacing", "4mm"});
  EXPECT_NE(open.err.find("bun_zipper.ply is open (5 boundary loops)"), std::string::npos) << open.err;
  run_ok({"fill-fan", kBunnyMesh.string(), "-o", arg("closed.ply")});
  const RunResult closed =
      run_ok({"scan-sim", arg("closed.ply"), "-o", arg("closed"), "--views", "1", "--spacing", "4mm"});
  EXPECT_EQ(closed.err, "");
}

// reconstruct on the bundled bunny at a coarse voxel, run once for the
// suite: the tests read what it wrote.
class CliReconstruct : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    folder_ = new TempFolder("reconstruct");
    result_ = new RunResult(run_holefill(
        {"reconstruct", kBunnyConf.string(), "--voxel", "3mm", "-o", (folder_->work() / "out/bunny.ply").string(),
         "--picture", (folder_->work() / "out/bunny.png").string(), "--evaluate", "--json", "--profile"},
        folder_->work(), folder_->capture(), std::chrono::seconds(300)));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete folder_;
    result_ = nullptr;
    folder_ = nullptr;
  }
  void SetUp() override { ASSERT_EQ(result_->status, 0) << describe(*result_); }
  static fs::path at(const std::string& name) { return folder_->work() / name; }

  static TempFolder* folder_;
  static RunResult* result_;
};
TempFolder* CliReconstruct::folder_ = nullptr;
RunResult* CliReconstruct::result_ = nullptr;

TEST_F(CliReconstruct, BunnyAtThreeMillimetresWritesAClosedMeshWithoutDegenerateFaces) {
  const mesh::TopologyReport report = mesh::topology_report(io::read_mesh(at("out/bunny.ply")));
  EXPECT_TRUE(report.is_closed);
  EXPECT_TRUE(report.is_manifold);
  EXPECT_EQ(report.boundary_loops, 0u);
  EXPECT_GT(report.faces, 1000u);
  // Samples exactly at the iso level do not make zero-area faces (24 here
  // before marching cubes kept its vertices inside their grid edges).
  EXPECT_EQ(report.degenerate_faces, 0u);
}

TEST_F(CliReconstruct, JsonReportsClosedTopologyOfTheWrittenMesh) {
  const json j = parse_json(*result_);
  EXPECT_EQ(j["topology"].value("closed", false), true);
  EXPECT_EQ(j.value("scans", 0), 10);
  EXPECT_DOUBLE_EQ(j.value("voxel_m", 0.0), 0.003);
  // The bunny is a sphere topologically; the cut filler must not add handles.
  EXPECT_EQ(j["topology"].value("largest_component_genus", -1), 0);
  // --evaluate: scan points lie on the mesh to well within a voxel on average.
  ASSERT_TRUE(j.contains("scan_to_mesh_m"));
  EXPECT_LT(j["scan_to_mesh_m"].value("mean", 1.0), 0.003);
  ASSERT_TRUE(j.contains("invented"));
  EXPECT_GE(j["invented"].value("fraction", -1.0), 0.0);
  EXPECT_LE(j["invented"].value("fraction", 2.0), 1.0);
  expect_report_json(j["topology"], mesh::topology_report(io::read_mesh(at("out/bunny.ply"))));
}

// Every second of the run belongs to a stage: the stages add up to the
// pipeline's total, and the command's wall time adds the picture, the
// file and the evaluation; --profile's rows (in the JSON, and as a table on
// stderr with --json) give each stage's work and rate.
TEST_F(CliReconstruct, StagesAccountForEverySecondAndProfileGivesRates) {
  const json j = parse_json(*result_);
  const json& t = j["seconds"];
  double stages = 0;
  for (const char* stage :
       {"load", "align", "merge", "stats", "ops", "fill", "handles", "extract", "caps", "fan", "report"}) {
    ASSERT_TRUE(t.contains(stage)) << stage;
    EXPECT_GE(t[stage].get<double>(), 0.0) << stage;
    stages += t[stage].get<double>();
  }
  const double total = t["total"].get<double>();
  EXPECT_NEAR(stages, total, 0.01 + 0.01 * total);
  EXPECT_NEAR(t["wall"].get<double>(),
              total + t["eval"].get<double>() + t["picture"].get<double>() + t["write"].get<double>(), 1e-6);
  EXPECT_GT(t["picture"].get<double>(), 0.0);
  EXPECT_GT(t["write"].get<double>(), 0.0);
  std::set<std::string> seen;
  for (const json& row : j["profile"]) {
    const std::string stage = row["stage"];
    seen.insert(stage);
    const double seconds = row["seconds"], work = row["work"], rate = row["per_second"];
    if (seconds > 0) {
      EXPECT_NEAR(rate, work / seconds, 1e-6 * rate) << stage;
    }
    if (t.contains(stage)) {
      EXPECT_DOUBLE_EQ(seconds, t[stage].get<double>()) << stage;
    }
  }
  for (const char* stage : {"load", "merge", "fill", "extract", "report", "picture", "write"})
    EXPECT_TRUE(seen.count(stage)) << stage;
  // Off a terminal, stderr holds one line per stage, then the table.
  EXPECT_NE(result_->err.find("\nmerge "), std::string::npos) << result_->err;
  EXPECT_NE(result_->err.find("\nmin-cut "), std::string::npos) << result_->err;
  EXPECT_NE(result_->err.find("stage "), std::string::npos) << result_->err;
  EXPECT_NE(result_->err.find("\nsum "), std::string::npos) << result_->err;
}

// --quiet silences the progress, before or after the command's name, and
// nothing else writes to stderr.
TEST(CliProgress, QuietLeavesStderrEmpty) {
  TempFolder folder("quiet");
  for (const bool before : {true, false}) {
    std::vector<std::string> args{
        "reconstruct", kBunnyConf.string(), "--voxel", "6mm", "-o", (folder.work() / "q.ply").string()};
    if (before)
      args.insert(args.begin(), "--quiet");
    else
      args.push_back("-q");
    const RunResult r = run_holefill(args, folder.work(), folder.capture(), std::chrono::seconds(120));
    ASSERT_EQ(r.status, 0) << describe(r);
    EXPECT_EQ(r.err, "") << (before ? "--quiet first" : "-q last");
  }
  const RunResult loud =
      run_holefill({"reconstruct", kBunnyConf.string(), "--voxel", "6mm", "-o", (folder.work() / "q.ply").string()},
                   folder.work(), folder.capture(), std::chrono::seconds(120));
  ASSERT_EQ(loud.status, 0) << describe(loud);
  EXPECT_NE(loud.err.find("merge "), std::string::npos) << loud.err;
}

// --evaluate with a .ply output: every vertex carries its distance to the
// nearest scan point as `quality`, in [0, 4 mm] (twice the 2 mm invented
// threshold), and the fraction above 2 mm is of the order of the invented
// area fraction.
TEST_F(CliReconstruct, EvaluatedPlyHasAQualityPerVertex) {
  const io::PlyData ply = io::read_ply(at("out/bunny.ply"));
  const io::PlyElement& vertex = *ply.find("vertex");
  const io::PlyProperty* quality = vertex.find("quality");
  ASSERT_NE(quality, nullptr);
  EXPECT_EQ(quality->type, io::PlyType::kFloat32);
  ASSERT_EQ(quality->values.size(), vertex.count);
  std::size_t above = 0;
  for (std::size_t v = 0; v < vertex.count; ++v) {
    EXPECT_GE(quality->values[v], 0.0);
    EXPECT_LE(quality->values[v], static_cast<double>(0.004f));
    above += quality->values[v] > 0.002;
  }
  const double fraction = parse_json(*result_)["invented"].value("fraction", -1.0);
  EXPECT_NEAR(static_cast<double>(above) / vertex.count, fraction, 0.1);
}

TEST_F(CliReconstruct, PictureIsAPng) {
  const auto size = png_size(at("out/bunny.png"));
  ASSERT_TRUE(size.has_value());
  EXPECT_GT(size->first, 0u);
}

TEST_F(CliReconstruct, ResultsTableWritesAMarkdownRow) {
  const json j = parse_json(*result_);
  write_text(at("bunny.json"), result_->out);
  const RunResult r =
      run_holefill({"results-table", at("bunny.json").string(), "-o", at("table.md").string(), "--title", "Bunny"},
                   folder_->work(), folder_->capture(), std::chrono::seconds(30));
  ASSERT_EQ(r.status, 0) << describe(r);
  const std::string md = read_text(at("table.md"));
  EXPECT_TRUE(md.starts_with("# Bunny\n")) << md;
  EXPECT_NE(md.find("| model | voxel |"), std::string::npos) << md;
  EXPECT_NE(md.find("|---|"), std::string::npos) << md;
  const std::string row_start = "| bun | 3.00 mm | ";
  const auto row = md.find(row_start);
  ASSERT_NE(row, std::string::npos) << md;
  std::string faces = " ";  // (not "a" + std::string: a GCC 12 -Wrestrict false positive)
  faces += j["topology"]["faces"].dump();
  faces += " |";
  EXPECT_NE(md.find(faces, row), std::string::npos) << md;
  EXPECT_NE(md.find("<img src=\"out/bunny.png\""), std::string::npos) << md;
  char fidelity[96];
  std::snprintf(fidelity, sizeof fidelity, " %.3f / %.3f / %.3f |", j["scan_to_mesh_m"]["mean"].get<double>() * 1e3,
                j["scan_to_mesh_m"]["p90"].get<double>() * 1e3, j["scan_to_mesh_m"]["p99"].get<double>() * 1e3);
  EXPECT_NE(md.find(fidelity, row), std::string::npos) << fidelity << " not in:\n" << md;
  EXPECT_EQ(std::count(md.begin(), md.end(), '\n'), 5) << md;  // heading, blank, header, rule, one row
}

TEST_F(CliReconstruct, UnwritableOutputAfterThePipelineExitsThree) {
  write_text(at("file"), "x");
  const RunResult r =
      run_holefill({"reconstruct", kBunnyConf.string(), "--voxel", "3mm", "-o", at("file/bunny.ply").string()},
                   folder_->work(), folder_->capture(), std::chrono::seconds(300));
  expect_error(r, 3, {"file/bunny.ply"});
  EXPECT_EQ(read_text(at("file")), "x");
}

}  // namespace
}  // namespace holefill::test

namespace holefill::test {
namespace {

// ---------------------------------------------------------------------------
// handles: the report of a volume or a mesh, JSON and picture.

using CliHandles = Cli;

TEST_F(CliHandles, DoubleTorusVolumeReportsTwoHandlesWithPictureAndJson) {
  run_ok({"synth", "double-torus", "-o", arg("v.hfv"), "--voxel", "0.05", "--views", "30"});
  const RunResult r = run_ok({"handles", arg("v.hfv"), "--radius", "16", "--json", "--picture", arg("h.png")});
  const json j = parse_json(r);
  EXPECT_EQ(j.at("before").at("genus"), 2);
  ASSERT_EQ(j.at("handles").size(), 2u);
  EXPECT_EQ(j.at("unlocated"), 0);
  for (const json& h : j.at("handles")) {
    EXPECT_FALSE(h.at("fill").is_null());
    EXPECT_FALSE(h.at("cut").is_null());
    EXPECT_EQ(h.at("cheaper"), "cut");
    EXPECT_EQ(h.at("cut").at("genus_change"), -1);
    EXPECT_GT(h.at("cut").at("evidence").at("seen").get<int>(), 0);
  }
  EXPECT_TRUE(png_size(at("h.png")).has_value());
  const RunResult table = run_ok({"handles", arg("v.hfv"), "--radius", "4"});
  EXPECT_NE(table.out.find("genus 2"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("2 larger than the search"), std::string::npos) << table.out;
}

TEST_F(CliHandles, ClosedMeshIsVoxelised) {
  run_ok({"synth", "torus", "-o", arg("t.hfv"), "--voxel", "0.05", "--views", "30"});
  run_ok({"extract", arg("t.hfv"), "-o", arg("t.ply")});
  const json j = parse_json(run_ok({"handles", arg("t.ply"), "--voxel", "0.05", "--radius", "16", "--json"}));
  EXPECT_EQ(j.at("before").at("genus"), 1);
  EXPECT_EQ(j.at("handles").size(), 1u);
}

TEST_F(CliHandles, BadInputsExitWithTheirClass) {
  expect_error(run({"handles", arg("none.hfv")}), 3, {"none.hfv"});
  write_text(at("bad.ply"), "ply\nformat ascii 1.0\nelement vertex 1\nend_header\n1 2\n");
  expect_error(run({"handles", arg("bad.ply")}), 2, {"bad.ply"});
  run_ok({"synth", "sphere", "-o", arg("s.hfv"), "--voxel", "0.25", "--views", "6"});
  expect_error(run({"handles", arg("s.hfv"), "--radius", "0"}), 2, {"--radius", "[1, 64]"});
  expect_error(run({"handles", arg("s.hfv"), "--picture", arg("p.jpg")}), 2, {"--picture", ".png"});
}

TEST_F(CliHandles, ReconstructPrintsTheHandleSummaryAndJson) {
  const RunResult r = run_ok({"reconstruct", kBunnyConf.string(), "-o", arg("b.ply"), "--voxel", "2mm"});
  EXPECT_NE(r.out.find("handles: genus"), std::string::npos) << r.out;
  const json j =
      parse_json(run_ok({"reconstruct", kBunnyConf.string(), "-o", arg("b.ply"), "--voxel", "2mm", "--json"}));
  EXPECT_EQ(j.at("handles").at("after").at("components"), 1);
  EXPECT_EQ(j.at("topology").at("components"), 1);
  const json none = parse_json(run_ok(
      {"reconstruct", kBunnyConf.string(), "-o", arg("b.ply"), "--voxel", "2mm", "--json", "--no-handle-removal"}));
  EXPECT_FALSE(none.contains("handles"));
  EXPECT_GT(none.at("topology").at("components").get<int>(), 1);
  expect_error(run({"reconstruct", kBunnyConf.string(), "-o", arg("b.ply"), "--handle-loop", "-1mm"}), 2,
               {"--handle-loop"});
  expect_error(run({"reconstruct", kBunnyConf.string(), "-o", arg("b.ply"), "--handle-method", "wood"}), 2,
               {"--handle-method", "thinning, reeb, both"});
  const json reeb = parse_json(run_ok(
      {"reconstruct", kBunnyConf.string(), "-o", arg("b.ply"), "--voxel", "2mm", "--json", "--handle-method", "reeb"}));
  EXPECT_EQ(reeb.at("handles").at("after").at("genus"), reeb.at("topology").at("genus"));
}

}  // namespace
}  // namespace holefill::test

namespace holefill::test {
namespace {

// ---------------------------------------------------------------------------
// align and jitter: refined poses written as a .conf every command reads.

using CliAlign = Cli;

TEST_F(CliAlign, RefinesMisalignedScansAndWritesAConfTheOtherCommandsRead) {
  run_ok({"scan-sim", kBunnyMesh.string(), "-o", arg("scans"), "--views", "6", "--spacing", "1mm", "--misalign",
          "0.5mm", "--seed", "3"});
  // Written in another folder: the scan files are named relative to it.
  fs::create_directories(at("refined"));
  const json j = parse_json(run_ok({"align", arg("scans/scans.conf"), "-o", arg("refined/aligned.conf"), "--json"}));
  ASSERT_EQ(j.at("scans").size(), 6u);
  EXPECT_TRUE(j.at("scans")[0].at("fixed").get<bool>());
  EXPECT_EQ(j.at("scans")[0].at("moved_mm").get<double>(), 0.0);
  EXPECT_EQ(j.at("scans")[0].at("file").get<std::string>(), "scan_0.ply");
  EXPECT_GT(j.at("scans")[1].at("moved_mm").get<double>(), 0.1);
  EXPECT_EQ(j.at("parts").get<int>(), 1);
  const double before = j.at("before").at("median_mm").get<double>();
  const double after = j.at("after").at("median_mm").get<double>();
  EXPECT_LT(after, 0.3 * before);
  ASSERT_FALSE(j.at("pairs").empty());
  for (const json& pair : j.at("pairs")) EXPECT_LT(pair.at("a").get<int>(), pair.at("b").get<int>());

  const std::string conf = read_text(at("refined/aligned.conf"));
  EXPECT_NE(conf.find("bmesh ../scans/scan_0.ply "), std::string::npos) << conf;
  // Measuring the written poses gives the residual align reported after.
  const json measured = parse_json(run_ok({"align", arg("refined/aligned.conf"), "--measure", "--json"}));
  EXPECT_NEAR(measured.at("before").at("median_mm").get<double>(), after, 0.05 * after);
  EXPECT_FALSE(measured.contains("after"));
  run_ok({"merge", arg("refined/aligned.conf"), "-o", arg("merged.hfv"), "--voxel", "2mm"});

  // The same scans fixed at another one, named by file.
  const json other = parse_json(
      run_ok({"align", arg("scans/scans.conf"), "-o", arg("other.conf"), "--fixed", "scan_2.ply", "--json"}));
  EXPECT_TRUE(other.at("scans")[2].at("fixed").get<bool>());
  EXPECT_FALSE(other.at("scans")[0].at("fixed").get<bool>());
  // The table names every scan and the pose graph.
  const RunResult table = run_ok({"align", arg("scans/scans.conf"), "-o", arg("table.conf")});
  EXPECT_NE(table.out.find("pose graph"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("scan_5.ply"), std::string::npos) << table.out;
}

TEST_F(CliAlign, ReconstructAlignsFirstAndReportsIt) {
  run_ok({"scan-sim", kBunnyMesh.string(), "-o", arg("scans"), "--views", "6", "--spacing", "1mm", "--misalign",
          "0.5mm", "--seed", "3"});
  // By default; --align says the same.
  const json j =
      parse_json(run_ok({"reconstruct", arg("scans/scans.conf"), "-o", arg("bunny.ply"), "--voxel", "2mm", "--json"}));
  EXPECT_FALSE(j.at("align").at("kept_given").get<bool>());
  ASSERT_TRUE(j.contains("align")) << j.dump();
  EXPECT_LT(j.at("align").at("after").at("median_mm").get<double>(),
            j.at("align").at("before").at("median_mm").get<double>());
  EXPECT_GT(j.at("seconds").at("align").get<double>(), 0.0);
  EXPECT_TRUE(j.at("topology").at("closed").get<bool>());
  const RunResult table =
      run_ok({"reconstruct", arg("scans/scans.conf"), "-o", arg("b2.ply"), "--voxel", "2mm", "--align"});
  EXPECT_NE(table.out.find("align: 6 scans"), std::string::npos) << table.out;
  const json plain = parse_json(
      run_ok({"reconstruct", arg("scans/scans.conf"), "-o", arg("b3.ply"), "--voxel", "2mm", "--no-align", "--json"}));
  EXPECT_FALSE(plain.contains("align"));
  EXPECT_LT(plain.at("seconds").at("align").get<double>(), 1e-3);
  expect_error(run({"reconstruct", arg("scans/scans.conf"), "-o", arg("b4.ply"), "--align", "--no-align"}), 2,
               {"--no-align"});
  EXPECT_FALSE(std::filesystem::exists(at("b4.ply")));
}

TEST_F(CliAlign, JitterMovesEveryPoseAndKeepsTheFiles) {
  run_ok({"scan-sim", kBunnyMesh.string(), "-o", arg("scans"), "--views", "4", "--spacing", "2mm"});
  run_ok({"jitter", arg("scans/scans.conf"), "-o", arg("j1.conf"), "--translation", "0.1mm", "--seed", "1"});
  run_ok({"jitter", arg("scans/scans.conf"), "-o", arg("j1b.conf"), "--translation", "0.1mm", "--seed", "1"});
  run_ok({"jitter", arg("scans/scans.conf"), "-o", arg("j2.conf"), "--translation", "0.1mm", "--seed", "2"});
  EXPECT_EQ(read_text(at("j1.conf")), read_text(at("j1b.conf")));
  EXPECT_NE(read_text(at("j1.conf")), read_text(at("j2.conf")));
  const std::string original = read_text(at("scans/scans.conf"));
  const std::string jittered = read_text(at("j1.conf"));
  EXPECT_NE(jittered.find("bmesh scans/scan_3.ply "), std::string::npos) << jittered;
  std::istringstream a(original), b(jittered);
  std::string la, lb;
  int lines = 0;
  while (std::getline(a, la) && std::getline(b, lb)) {
    EXPECT_NE(la.substr(la.find(' ', 6)), lb.substr(lb.find(' ', 6)));
    ++lines;
  }
  EXPECT_EQ(lines, 4);
  const json measured = parse_json(run_ok({"align", arg("j1.conf"), "--measure", "--json"}));
  EXPECT_EQ(measured.at("scans").size(), 4u);
}

TEST_F(CliAlign, BadOptionsExitTwoAndWriteNothing) {
  run_ok({"scan-sim", kBunnyMesh.string(), "-o", arg("scans"), "--views", "3", "--spacing", "3mm"});
  const std::string conf = arg("scans/scans.conf");
  expect_error(run({"align", conf}), 2, {"-o"});
  expect_error(run({"align", conf, "--measure", "-o", arg("x.conf")}), 2, {"--measure"});
  expect_error(run({"align", conf, "-o", arg("x.conf"), "--fixed", "7"}), 2, {"--fixed", "'7'"});
  expect_error(run({"align", conf, "-o", arg("x.conf"), "--fixed", "nosuch.ply"}), 2, {"--fixed", "nosuch.ply"});
  expect_error(run({"align", conf, "-o", arg("x.conf"), "--final-distance", "5mm"}), 2, {"--final-distance"});
  expect_error(run({"align", conf, "-o", arg("x.conf"), "--sample-spacing", "-1"}), 2, {"--sample-spacing"});
  expect_error(run({"align", conf, "-o", arg("x.txt")}), 2, {"x.txt"});
  expect_no_output(at("x.conf"));
  expect_error(run({"jitter", conf, "-o", arg("x.conf"), "--rotation-deg", "-1"}), 2, {"--rotation-deg"});
  expect_no_output(at("x.conf"));
  expect_error(run({"align", arg("missing.conf"), "-o", arg("x.conf")}), 3, {"missing.conf"});
}

// ---------------------------------------------------------------------------
// Holes with a known answer: scan-sim --no-data-cap, and reconstruct limited
// to a box with --bounds.

using CliHoles = Cli;

TEST_F(CliHoles, NoDataCapMakesAHoleThatTheDefaultCloses) {
  run_ok({"scan-sim", kBunnyMesh.string(), "-o", arg("full"), "--views", "6", "--spacing", "1.5mm"});
  run_ok({"scan-sim", kBunnyMesh.string(), "-o", arg("capped"), "--views", "6", "--spacing", "1.5mm", "--no-data-cap",
          "0,1,0,30", "--no-data-cap", "1,0,0,20"});
  const json full = parse_json(run_ok(
      {"reconstruct", arg("full/scans.conf"), "-o", arg("full.ply"), "--voxel", "3mm", "--fill", "none", "--json"}));
  const json capped = parse_json(run_ok({"reconstruct", arg("capped/scans.conf"), "-o", arg("capped.ply"), "--voxel",
                                         "3mm", "--fill", "none", "--json"}));
  EXPECT_LT(capped.at("scan_points").get<std::size_t>(), full.at("scan_points").get<std::size_t>());
  // The open surface has no vertex well inside the caps (10 degrees in from
  // the rim); the full one has many there.
  const auto [lo, hi] = bounding_box(io::read_mesh(kBunnyMesh).positions);
  const Vec3f center = (lo + hi) * 0.5f;
  const auto inside_caps = [&](const Mesh& m) {
    std::size_t n = 0;
    for (const Vec3f& p : m.positions) {
      const Vec3f d = normalized(p - center);
      n += d.y > std::cos(20 * 3.14159265f / 180) || d.x > std::cos(10 * 3.14159265f / 180);
    }
    return n;
  };
  EXPECT_EQ(inside_caps(io::read_mesh(at("capped.ply"))), 0u);
  EXPECT_GT(inside_caps(io::read_mesh(at("full.ply"))), 50u);
  const json closed = parse_json(
      run_ok({"reconstruct", arg("capped/scans.conf"), "-o", arg("closed.ply"), "--voxel", "3mm", "--json"}));
  EXPECT_TRUE(closed.at("topology").at("closed").get<bool>());
  EXPECT_EQ(closed.at("topology").at("components").get<std::size_t>(), 1u);
  for (const char* bad : {"0,1,0", "0,0,0,30", "0,1,0,0", "0,1,0,200", "a,b,c,d"})
    expect_error(run({"scan-sim", kBunnyMesh.string(), "-o", arg("bad"), "--no-data-cap", bad}), 2, {"--no-data-cap"});
  EXPECT_FALSE(fs::exists(at("bad")));
}

TEST_F(CliHoles, HolesListsTheCapsOfAScanWithNoDataThere) {
  run_ok({"synth", "sphere", "-o", arg("s.hfv"), "--voxel", "0.0007", "--scale", "0.035"});
  run_ok({"extract", arg("s.hfv"), "-o", arg("s.ply")});
  run_ok({"scan-sim", arg("s.ply"), "-o", arg("scans"), "--views", "16", "--spacing", "0.5mm", "--no-data-cap",
          "0,1,0,40"});
  run_ok({"merge", arg("scans/scans.conf"), "-o", arg("m.hfv"), "--voxel", "1mm"});
  const json j = parse_json(run_ok({"holes", arg("m.hfv"), "--min-area", "10", "--json"}));
  ASSERT_EQ(j.at("holes").size(), 1u) << j.dump();
  const json& h = j.at("holes")[0];
  EXPECT_EQ(h.at("id").get<int>(), 0);
  // The lid across a 40 degree cap of a 35 mm sphere: 26.8 mm up, 1590 mm^2.
  EXPECT_NEAR(h.at("center_mm")[1].get<double>(), 26.8, 2.0);
  EXPECT_NEAR(h.at("area_mm2").get<double>(), 1590, 400);
  EXPECT_GT(h.at("rim_voxels").get<int>(), 0);
  EXPECT_EQ(h.at("box_voxels").size(), 6u);
  EXPECT_GE(j.at("all").get<std::size_t>(), 1u);
  const RunResult table = run_ok({"holes", arg("m.hfv"), "--min-area", "10"});
  EXPECT_NE(table.out.find("of at least 10 mm^2"), std::string::npos) << table.out;
  // Already filled: the same hole, with flat caps (the cut's UNSEEN-EMPTY
  // lid) and with the default smooth caps (which a kept volume holds as
  // derived distances): the round cap's surface voxels lie higher, nearer
  // the sphere's top (35 mm) than the lid's plane.
  double centre_y[2] = {0, 0};
  for (int smooth = 0; smooth < 2; ++smooth) {
    const std::string kept = smooth ? "smooth.hfv" : "flat.hfv";
    run_ok({"reconstruct", arg("scans/scans.conf"), "-o", arg("r.ply"), "--voxel", "1mm", "--ops", "none",
            "--no-handle-removal", "--caps", smooth ? "smooth" : "flat", "--keep-volume", arg(kept)});
    const json f = parse_json(run_ok({"holes", arg(kept), "--filled", "--min-area", "10", "--json"}));
    ASSERT_EQ(f.at("holes").size(), 1u) << kept << ": " << f.dump();
    centre_y[smooth] = f.at("holes")[0].at("center_mm")[1].get<double>();
    EXPECT_GT(f.at("holes")[0].at("rim_voxels").get<int>(), 0) << kept;
  }
  EXPECT_NEAR(centre_y[0], 26.8, 2.0);
  EXPECT_GT(centre_y[1], centre_y[0] + 2.0);
  expect_error(run({"holes", arg("m.hfv"), "--min-area", "-1"}), 2, {"--min-area"});
  expect_error(run({"holes", arg("missing.hfv")}), 3, {"missing.hfv"});
}

// The default caps are round: the capped sphere's top comes back near the
// sphere's, against the cut's flat lid 8 mm below; --caps flat keeps the
// lid; bad values are refused before any work.
TEST_F(CliHoles, ReconstructShapesTheCapsUnlessAskedForFlatOnes) {
  run_ok({"synth", "sphere", "-o", arg("s.hfv"), "--voxel", "0.0007", "--scale", "0.035"});
  run_ok({"extract", arg("s.hfv"), "-o", arg("s.ply")});
  const Mesh truth = io::read_mesh(at("s.ply"));
  run_ok({"scan-sim", arg("s.ply"), "-o", arg("scans"), "--views", "16", "--spacing", "0.5mm", "--no-data-cap",
          "0,1,0,40"});
  const json smooth =
      parse_json(run_ok({"reconstruct", arg("scans/scans.conf"), "-o", arg("smooth.ply"), "--voxel", "1mm", "--json"}));
  const json flat = parse_json(run_ok(
      {"reconstruct", arg("scans/scans.conf"), "-o", arg("flat.ply"), "--voxel", "1mm", "--caps", "flat", "--json"}));
  ASSERT_TRUE(smooth.contains("caps")) << smooth.dump();
  EXPECT_FALSE(flat.contains("caps"));
  EXPECT_GE(smooth.at("caps").at("caps").get<int>(), 1);
  EXPECT_GT(smooth.at("seconds").at("caps").get<double>(), 0.0);
  EXPECT_EQ(smooth.at("topology").at("genus"), 0);
  EXPECT_EQ(flat.at("topology").at("genus"), 0);
  const auto top = [](const Mesh& m) {
    float y = -1e9f;
    for (const Vec3f& p : m.positions) y = std::max(y, p.y);
    return y;
  };
  const float true_top = top(truth);
  EXPECT_NEAR(top(io::read_mesh(at("smooth.ply"))), true_top, 0.0015f);
  EXPECT_LT(top(io::read_mesh(at("flat.ply"))), true_top - 0.006f);
  // `compare` measures the caps against the true sphere: within the goal of
  // docs/pipeline.md (mean below half a voxel, max below 1.5), the flat lid
  // far off; a mesh against itself is at distance zero.
  const json round_cap =
      parse_json(run_ok({"compare", arg("smooth.ply"), arg("s.ply"), "--cone", "0,1,0,40", "--json"}));
  const json flat_cap = parse_json(run_ok({"compare", arg("flat.ply"), arg("s.ply"), "--cone", "0,1,0,40", "--json"}));
  EXPECT_GT(round_cap.at("vertices").get<int>(), 1000);
  EXPECT_LT(round_cap.at("mean_m").get<double>(), 0.0005);
  EXPECT_LT(round_cap.at("max_m").get<double>(), 0.0015);
  EXPECT_GT(flat_cap.at("mean_m").get<double>(), 0.002);
  EXPECT_GT(flat_cap.at("max_m").get<double>(), 0.006);
  const json itself = parse_json(run_ok({"compare", arg("s.ply"), arg("s.ply"), "--json"}));
  EXPECT_EQ(itself.at("vertices").get<std::size_t>(), truth.positions.size());
  EXPECT_LT(itself.at("max_m").get<double>(), 1e-9);
  expect_error(run({"compare", arg("smooth.ply"), arg("s.ply"), "--cone", "0,0,0,40"}), 2, {"--cone", "zero"});
  expect_error(run({"compare", arg("smooth.ply"), arg("missing.ply")}), 3, {"missing.ply"});
  expect_error(run({"reconstruct", arg("scans/scans.conf"), "-o", arg("bad.ply"), "--caps", "round"}), 2, {"--caps"});
  expect_error(run({"reconstruct", arg("scans/scans.conf"), "-o", arg("bad.ply"), "--cap-continuity", "3"}), 2,
               {"--cap-continuity"});
  EXPECT_FALSE(fs::exists(at("bad.ply")));
}

// The kept volume holds the round caps: extracted again it is closed, of
// genus 0, and its cap is within the goal of docs/pipeline.md like the
// pipeline's own mesh; with --caps flat the kept volume's lid stays flat.
TEST_F(CliHoles, KeptVolumeHoldsTheRoundCaps) {
  run_ok({"synth", "sphere", "-o", arg("s.hfv"), "--voxel", "0.0007", "--scale", "0.035"});
  run_ok({"extract", arg("s.hfv"), "-o", arg("s.ply")});
  run_ok({"scan-sim", arg("s.ply"), "-o", arg("scans"), "--views", "16", "--spacing", "0.5mm", "--no-data-cap",
          "0,1,0,40"});
  run_ok(
      {"reconstruct", arg("scans/scans.conf"), "-o", arg("r.ply"), "--voxel", "1mm", "--keep-volume", arg("kept.hfv")});
  run_ok({"reconstruct", arg("scans/scans.conf"), "-o", arg("f.ply"), "--voxel", "1mm", "--caps", "flat",
          "--keep-volume", arg("flat.hfv")});
  run_ok({"extract", arg("kept.hfv"), "-o", arg("again.ply")});
  run_ok({"extract", arg("flat.hfv"), "-o", arg("flat_again.ply")});
  const json report = parse_json(run_ok({"stats", arg("again.ply"), "--json"}));
  EXPECT_TRUE(report.at("closed").get<bool>()) << report.dump();
  EXPECT_EQ(report.at("genus"), 0);
  EXPECT_EQ(report.at("components"), 1);
  const json cap = parse_json(run_ok({"compare", arg("again.ply"), arg("s.ply"), "--cone", "0,1,0,40", "--json"}));
  const json flat =
      parse_json(run_ok({"compare", arg("flat_again.ply"), arg("s.ply"), "--cone", "0,1,0,40", "--json"}));
  EXPECT_GT(cap.at("vertices").get<int>(), 1000);
  EXPECT_LT(cap.at("mean_m").get<double>(), 0.0005);
  EXPECT_LT(cap.at("max_m").get<double>(), 0.0015);
  EXPECT_GT(flat.at("max_m").get<double>(), 0.006);
}

// The voxels whose state differs between two volumes of the same grid.
std::vector<std::array<int, 3>> changed_voxels(const volume::Volume& a, const volume::Volume& b) {
  std::vector<std::array<int, 3>> out;
  const Dims d = a.dims();
  std::vector<volume::State> la(static_cast<std::size_t>(d.x)), lb(static_cast<std::size_t>(d.x));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      a.encoded_line(y, z).decode_states(la);
      b.encoded_line(y, z).decode_states(lb);
      for (int x = 0; x < d.x; ++x)
        if (la[x] != lb[x]) out.push_back({x, y, z});
    }
  return out;
}

TEST_F(CliHoles, OpsPerHoleChangesOnlyInsideTheHolesBoxes) {
  run_ok({"synth", "sphere", "-o", arg("s.hfv"), "--voxel", "0.0007", "--scale", "0.035"});
  run_ok({"extract", arg("s.hfv"), "-o", arg("s.ply")});
  run_ok({"scan-sim", arg("s.ply"), "-o", arg("scans"), "--views", "16", "--spacing", "0.5mm", "--no-data-cap",
          "0,1,0,40", "--no-data-cap", "1,0,0,20"});
  run_ok({"merge", arg("scans/scans.conf"), "-o", arg("m.hfv"), "--voxel", "1mm"});
  const json listed = parse_json(run_ok({"holes", arg("m.hfv"), "--min-area", "10", "--json"}));
  ASSERT_EQ(listed.at("holes").size(), 2u) << listed.dump();
  const auto box_of = [&](int k, int margin) {
    const json& b = listed.at("holes")[k].at("box_voxels");
    return Box{b[0].get<int>() - margin, b[1].get<int>() + margin, b[2].get<int>() - margin,
               b[3].get<int>() + margin, b[4].get<int>() - margin, b[5].get<int>() + margin};
  };
  const volume::Volume before = volume::read_volume(at("m.hfv"));

  const RunResult both =
      run_ok({"ops", arg("m.hfv"), "-o", arg("both.hfv"), "--ops", "dilate:2", "--per-hole", "--min-area", "10"});
  EXPECT_NE(both.out.find("2 hole(s)"), std::string::npos) << both.out;
  const auto changed = changed_voxels(before, volume::read_volume(at("both.hfv")));
  EXPECT_FALSE(changed.empty());
  for (const auto& [x, y, z] : changed)
    ASSERT_TRUE(box_of(0, 2).contains(x, y, z) || box_of(1, 2).contains(x, y, z)) << x << " " << y << " " << z;

  // The side cap's lid lies a few voxels inside the carved boundary the
  // operators act on: a margin of 4 reaches it.
  run_ok({"ops", arg("m.hfv"), "-o", arg("one.hfv"), "--ops", "dilate:2", "--hole", "1", "--margin", "4"});
  const auto one = changed_voxels(before, volume::read_volume(at("one.hfv")));
  EXPECT_FALSE(one.empty());
  for (const auto& [x, y, z] : one) ASSERT_TRUE(box_of(1, 4).contains(x, y, z)) << x << " " << y << " " << z;

  expect_error(run({"ops", arg("m.hfv"), "-o", arg("bad.hfv"), "--ops", "dilate:1", "--hole", "99"}), 2,
               {"--hole", "99"});
  expect_error(
      run({"ops", arg("m.hfv"), "-o", arg("bad.hfv"), "--ops", "dilate:1", "--per-hole", "--box", "0:5,0:5,0:5"}), 2,
      {"--per-hole", "--box"});
  expect_error(run({"ops", arg("m.hfv"), "-o", arg("bad.hfv"), "--ops", "dilate:1", "--per-hole", "--margin", "-1"}), 2,
               {"--margin"});
  expect_no_output(at("bad.hfv"));
}

TEST_F(CliHoles, ReconstructWithinBoundsStaysInTheBox) {
  run_ok({"scan-sim", kBunnyMesh.string(), "-o", arg("scans"), "--views", "6", "--spacing", "2mm"});
  // The bunny mesh spans about x -0.095..0.061, y 0.033..0.187, z -0.062..0.059: keep its upper half.
  const json j = parse_json(run_ok({"reconstruct", arg("scans/scans.conf"), "-o", arg("top.ply"), "--voxel", "3mm",
                                    "--bounds", "-0.12,0.11,-0.09,0.09,0.21,0.09", "--json"}));
  EXPECT_TRUE(j.at("topology").at("closed").get<bool>());
  const Mesh top = io::read_mesh(at("top.ply"));
  ASSERT_FALSE(top.positions.empty());
  float lowest = 1;
  for (const Vec3f& p : top.positions) lowest = std::min(lowest, p.y);
  EXPECT_GT(lowest, 0.11f - 0.0031f);
  expect_error(run({"reconstruct", arg("scans/scans.conf"), "-o", arg("bad.ply"), "--bounds", "0,0,0,1,1"}), 2,
               {"--bounds"});
  expect_error(run({"reconstruct", arg("scans/scans.conf"), "-o", arg("bad.ply"), "--bounds", "0,0,0,1,-1,1"}), 2,
               {"--bounds", "min corner"});
  expect_no_output(at("bad.ply"));
}

// ---------------------------------------------------------------------------
// Bounded resources (exit 6), inputs that name nothing, debris, ranges.

using CliResources = Cli;

TEST_F(CliResources, MergeOverTheMemoryLimitExitsSixWithTheEstimateAndTheFlag) {
  expect_error(run({"merge", kBunnyConf.string(), "--voxel", "0.5mm", "-o", arg("v.hfv"), "--max-memory", "1MB"}), 6,
               {"merge needs about", "361 x 339 x 266 grid", "more than the limit of 1.0 MB (--max-memory)"});
  expect_no_output(at("v.hfv"));
  expect_error(run({"merge", kBunnyConf.string(), "--voxel", "0.5mm", "-o", arg("v.hfv"), "--max-memory", "lots"}), 2,
               {"--max-memory", "'lots' is not a size"});
}

TEST_F(CliResources, ATinyVoxelIsRefusedAtOnceNotAfterMinutes) {
  // 0.05 mm on the bunny is a 3522 x 3305 x 2578 grid (3e10 voxels): the
  // estimate says so before anything large is allocated.
  const RunResult r =
      run({"reconstruct", kBunnyConf.string(), "--voxel", "0.05mm", "-o", arg("b.ply"), "--max-memory", "4GB"},
          std::chrono::seconds(30));
  expect_error(r, 6, {"reconstruct needs about", "3522 x 3305 x 2578 grid", "(--max-memory)"});
  expect_no_output(at("b.ply"));
  // Finer still, the grid passes the largest dimension a volume may have.
  expect_error(run({"merge", kBunnyConf.string(), "--voxel", "0.001mm", "-o", arg("v.hfv")}), 2,
               {"--voxel", "more than 65536 voxels"});
}

TEST_F(CliResources, ScansFarApartAreRefusedByTheEstimate) {
  // Two bunny scans 100 m apart on every axis, at 5 mm: a 20000^3 grid,
  // whose line index alone is 6.4 GB.
  const fs::path scans = kBunnyConf.parent_path();
  write_text(at("far.conf"), "bmesh " + (scans / "bun000.ply").string() + " 0 0 0 0 0 0 1\n" + "bmesh " +
                                 (scans / "bun045.ply").string() + " 100 100 100 0 0 0 1\n");
  expect_error(run({"merge", arg("far.conf"), "--voxel", "5mm", "-o", arg("v.hfv"), "--max-memory", "2GB"},
                   std::chrono::seconds(30)),
               6, {"merge needs about", "line index"});
  expect_no_output(at("v.hfv"));
}

TEST_F(CliResources, ImportRawWithDimsTheFilesDoNotHoldIsRefusedBeforeAllocating) {
  // 1 x 20000 x 20000 would be 400 M lines (6.4 GB of line index): the file
  // sizes are checked first.
  write_text(at("states.raw"), std::string(64, '\1'));
  expect_error(run({"import-raw", "--dims", "1", "20000", "20000", "--states", arg("states.raw"), "-o", arg("v.hfv")},
                   std::chrono::seconds(20)),
               2, {"states.raw", "64 bytes, expected 400000000"});
  expect_no_output(at("v.hfv"));
}

TEST_F(CliResources, AHugeDeclaredVolumeIsReadInTimeItsRunsTake) {
  // 65536 x 1024 x 1024 EMPTY voxels (6.9e10) in a 5 MB file: reading costs
  // its 1M runs, not its voxels.
  volume::write_volume(volume::Volume({volume::kMaxDimension, 1024, 1024}, 0.001, {0, 0, 0}, volume::Element::empty()),
                       at("huge.hfv"));
  const RunResult r = run({"info", arg("huge.hfv")}, std::chrono::seconds(60));
  EXPECT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("68719476736"), std::string::npos) << r.out;
}

TEST_F(CliResources, AVolumeWhoseFillWouldNotFitIsRefusedBeforeTheCut) {
  volume::write_volume(volume::Volume({2000, 1000, 1000}, 0.001, {0, 0, 0}, volume::Element::unseen()), at("big.hfv"));
  expect_error(run({"holes", arg("big.hfv"), "--max-memory", "1GB"}), 6,
               {"holes needs about", "2000 x 1000 x 1000 grid to fill", "(--max-memory)"});
  expect_error(run({"handles", arg("big.hfv"), "--max-memory", "1GB"}), 6, {"handles needs about"});
  expect_error(run({"extract", arg("big.hfv"), "-o", arg("m.ply"), "--max-memory", "10MB"}), 6,
               {"extract needs about", "slabs of 2000 x 1000 voxels"});
  expect_error(
      run({"slice", arg("big.hfv"), "--axis", "z", "--index", "0", "-o", arg("s.png"), "--max-memory", "10MB"}), 6,
      {"slice needs about"});
  expect_no_output(at("m.ply"));
  expect_no_output(at("s.png"));
}

using CliNamedErrors = Cli;

TEST_F(CliNamedErrors, AConfWithNoScansOrNoPointsNamesTheConf) {
  write_text(at("empty.conf"), "");
  expect_error(run({"merge", arg("empty.conf"), "--voxel", "1mm", "-o", arg("v.hfv")}), 2,
               {"empty.conf", "names no scans", "bmesh FILE"});
  // Option fields in messages become flags ("threads" -> "--threads"), but
  // never inside a path.
  fs::create_directories(at("threads"));
  write_text(at("threads/empty.conf"), "");
  expect_error(run({"merge", "threads/empty.conf", "--voxel", "1mm", "-o", arg("v.hfv")}), 2,
               {"holefill: threads/empty.conf: names no scans"});
  write_text(at("camera.conf"), "camera 0 0 0 0 0 0 1\n");
  expect_error(run({"reconstruct", arg("camera.conf"), "--voxel", "1mm", "-o", arg("m.ply")}), 2,
               {"camera.conf", "names no scans"});
  // A scan with no points at all: a grid of 2 x 2 cells, all empty.
  write_text(at("none.ply"),
             "ply\nformat ascii 1.0\nobj_info num_cols 2\nobj_info num_rows 2\nelement vertex 0\n"
             "property float x\nproperty float y\nproperty float z\nelement range_grid 4\n"
             "property list uchar int vertex_indices\nend_header\n0\n0\n0\n0\n");
  write_text(at("none.conf"), "bmesh none.ply 0 0 0 0 0 0 1\n");
  expect_error(run({"merge", arg("none.conf"), "--voxel", "1mm", "-o", arg("v.hfv")}), 2,
               {"none.conf", "no scan it names holds any points", "none.ply"});
  expect_no_output(at("v.hfv"));
  expect_no_output(at("m.ply"));
}

TEST_F(CliNamedErrors, AVolumeWithAnAbsurdVoxelSizeIsRefusedNamingTheFile) {
  volume::write_volume(volume::Volume({4, 2, 1}, 0.001, {0, 0, 0}, volume::Element::empty()), at("v.hfv"));
  std::string bytes = read_text(at("v.hfv"));
  const double tiny = 1e-300;
  std::memcpy(bytes.data() + 28, &tiny, 8);  // the voxel size (docs/hfv-format.md)
  // The checksum is not fixed: the reader refuses the file either way, and
  // must name it.
  write_text(at("v.hfv"), bytes);
  expect_error(run({"extract", arg("v.hfv"), "-o", arg("m.ply")}), 2, {"v.hfv"});
  expect_no_output(at("m.ply"));
}

using CliDebris = Cli;

TEST_F(CliDebris, ACommandFailingOnALaterOutputLeavesNoneOfThem) {
  run_ok({"synth", "sphere", "--voxel", "0.25", "--views", "6", "-o", arg("v.hfv")});
  expect_error(run({"export-raw", arg("v.hfv"), "--states", arg("a.raw"), "--distance", arg("nodir/b.raw")}), 3,
               {"nodir/b.raw"});
  expect_no_output(at("a.raw"));
}

TEST_F(CliDebris, AnInterruptDuringTheWritesRemovesTheTemporaries) {
  // export-raw of a 176^3 volume writes about 110 MB to four files (a third
  // of a second), all kept as temporaries until the last is written: SIGINT
  // arrives while they exist, and the handler removes them.
  run_ok({"synth", "sphere", "--voxel", "0.012", "--views", "2", "-o", arg("v.hfv")});
  const Spawned child = spawn({"export-raw", arg("v.hfv"), "--states", arg("s.raw"), "--distance", arg("d.raw"),
                               "--weight", arg("w.raw"), "--normals", arg("n.raw")});
  auto temporaries = [&] {
    int n = 0;
    for (const auto& entry : fs::directory_iterator(folder_.work()))
      n += entry.path().filename().string().find(".tmp") != std::string::npos;
    return n;
  };
  bool seen = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!seen && std::chrono::steady_clock::now() < deadline && ::waitpid(child.pid, nullptr, WNOHANG) == 0) {
    seen = temporaries() >= 2;  // one output done and staged, the next under way
    if (!seen) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(seen) << "the temporaries never appeared (volume too small to catch the writes?)";
  ::kill(child.pid, SIGINT);
  const RunResult r = wait_holefill(child, std::chrono::seconds(60));
  EXPECT_EQ(r.status, 128 + SIGINT) << describe(r);
  EXPECT_EQ(temporaries(), 0);
  for (const char* name : {"s.raw", "d.raw", "w.raw", "n.raw"}) EXPECT_FALSE(fs::exists(at(name))) << name;
}

using CliRanges = Cli;

TEST_F(CliRanges, EveryRangeTheHelpGivesIsEnforced) {
  // Every INT or FLOAT option whose help states a range ([a, b], (a, b] or
  // >= a) is given a value just outside it, in an otherwise valid command
  // line: the command must refuse it (exit 1 or 2) naming the option, and
  // write nothing. A command whose help gives a range must be listed here.
  run_ok({"synth", "sphere", "--voxel", "0.25", "--views", "6", "-o", arg("v.hfv")});
  run_ok({"stats", kBunnyMesh.string()});
  const std::map<std::string, std::vector<std::string>> valid = {
      {"align", {"align", kBunnyConf.string(), "-o", arg("out.conf")}},
      {"fill-fan", {"fill-fan", kBunnyMesh.string(), "-o", arg("out.ply")}},
      {"handles", {"handles", arg("v.hfv"), "--picture", arg("out.png")}},
      {"merge", {"merge", kBunnyConf.string(), "--voxel", "5mm", "-o", arg("out.hfv")}},
      {"reconstruct", {"reconstruct", kBunnyConf.string(), "--voxel", "5mm", "-o", arg("out.ply")}},
      {"ops", {"ops", arg("v.hfv"), "-o", arg("out.hfv"), "--ops", "expand:1"}},
      {"scan-sim", {"scan-sim", kBunnyMesh.string(), "-o", arg("out_dir")}},
      {"slice", {"slice", arg("v.hfv"), "--axis", "z", "--index", "3", "-o", arg("out.png")}},
      {"synth", {"synth", "sphere", "--voxel", "0.25", "-o", arg("out.hfv")}},
      // Valid, it would serve until stopped; every range is checked before that.
      {"view", {"view", kBunnyConf.string(), "--voxel", "5mm"}},
  };
  const std::regex option_line(R"(^\s+(?:-\w,)?(--[\w-]+)(?:\s+(INT|FLOAT|UINT)\S*)?(.*)$)");
  const std::regex closed(R"(\[(-?[0-9.]+), (-?[0-9.]+)\])"), half_open(R"(\((-?[0-9.]+), (-?[0-9.]+)\])"),
      at_least(R"(>= (-?[0-9.]+))");
  const RunResult top = run_ok({"--help"});
  std::istringstream commands(top.out.substr(top.out.find("Subcommands:")));
  std::string line;
  std::getline(commands, line);
  int checked = 0;
  while (std::getline(commands, line)) {
    std::istringstream words(line);
    std::string command;
    if (!(words >> command)) continue;
    if (command == "view" && !HOLEFILL_WITH_VIEWER) continue;  // refused whatever its options (features_test.cpp)
    const RunResult help = run_ok({command, "--help"});
    std::istringstream lines(help.out);
    std::string option, type;
    while (std::getline(lines, line)) {
      std::smatch m;
      std::string text = line;
      if (std::regex_match(line, m, option_line)) {
        option = m[1];
        type = m[2];
        text = m[3];
      }
      if (option.empty() || type.empty() || text.find("clamped") != std::string::npos) continue;
      const double step = type == "FLOAT" ? 0.5 : 1.0;
      std::vector<double> outside;
      if (std::regex_search(text, m, closed))
        outside = {std::stod(m[1]) - step, std::stod(m[2]) + step};
      else if (std::regex_search(text, m, half_open))
        outside = {std::stod(m[1]), std::stod(m[2]) + step};
      else if (std::regex_search(text, m, at_least))
        outside = {std::stod(m[1]) - step};
      if (outside.empty()) continue;
      ASSERT_TRUE(valid.count(command)) << command << " " << option << " states a range: list a valid command line";
      for (double value : outside) {
        std::vector<std::string> args = valid.at(command);
        char number[32];
        std::snprintf(number, sizeof number, "%g", value);
        args.insert(args.end(), {option, number});
        const RunResult r = run(args, std::chrono::seconds(60));
        EXPECT_TRUE(r.status == 1 || r.status == 2) << command << " " << option << " " << number << ": " << describe(r);
        EXPECT_NE(r.err.find(option), std::string::npos) << command << " " << option << " " << number << ": " << r.err;
        for (const char* out : {"out.conf", "out.ply", "out.hfv", "out_dir", "out.png"}) {
          expect_no_output(at(out));
          fs::remove_all(at(out));  // so that one failure does not repeat in every later case
        }
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 20);  // as many as the help stated when this test was written
}

#if HOLEFILL_WITH_VIEWER
using CliReconstructView = Cli;

TEST_F(CliReconstructView, ServesTheRepairedVolumeAndStopsCleanlyOnCtrlC) {
  // reconstruct --view writes its outputs, then serves the repaired volume
  // on 127.0.0.1 with a token until SIGINT, and exits 0.
  const Spawned child =
      spawn({"reconstruct", kBunnyConf.string(), "--voxel", "2mm", "-o", arg("b.ply"), "--view", "--view-port", "0"});
  std::string out;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (out.find("serving on") == std::string::npos && std::chrono::steady_clock::now() < deadline &&
         ::waitpid(child.pid, nullptr, WNOHANG) == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    out = read_text(child.out_path);
  }
  ASSERT_NE(out.find("serving on http://127.0.0.1:"), std::string::npos) << out;
  EXPECT_NE(out.find("/?token="), std::string::npos) << out;
  EXPECT_NE(out.find("(repaired)"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(at("b.ply")));  // written before serving
  ::kill(child.pid, SIGINT);
  const RunResult r = wait_holefill(child, std::chrono::seconds(30));
  EXPECT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("holefill view: stopped"), std::string::npos) << r.out;
}
#endif

}  // namespace
}  // namespace holefill::test
