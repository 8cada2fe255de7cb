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

const fs::path kBinary = fs::path(HOLEFILL_BINARY_DIR) / "holefill";
const fs::path kBunnyMesh = fs::path(HOLEFILL_DATA_DIR) / "bunny/reconstruction/bun_zipper.ply";
const fs::path kBunnyConf = fs::path(HOLEFILL_DATA_DIR) / "bunny/scans/bun.conf";

struct RunResult {
  int status = -1;  // exit status; 128 + signal if killed
  std::string out;  // stdout
  std::string err;  // stderr
};

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_text(const fs::path& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  ASSERT_TRUE(out.good()) << path;
}

// A running `holefill`: its process and the files its streams go to.
struct Spawned {
  pid_t pid = -1;
  std::string out_path, err_path;
};

// Starts `holefill args...` in `cwd`, stdout and stderr going to files in
// `capture` (outside `cwd`, so they never look like outputs).
Spawned spawn_holefill(const std::vector<std::string>& args, const fs::path& cwd, const fs::path& capture) {
  static int counter = 0;
  const int n = counter++;
  Spawned child;
  child.out_path = (capture / ("stdout_" + std::to_string(n))).string();
  child.err_path = (capture / ("stderr_" + std::to_string(n))).string();
  const std::string cwd_text = cwd.string();
  const std::string binary = kBinary.string();

  std::vector<std::string> words = {binary};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, child.out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, child.err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addchdir_np(&actions, cwd_text.c_str());
  const int rc = posix_spawn(&child.pid, binary.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    ADD_FAILURE() << "cannot start " << binary << ": " << std::strerror(rc);
    child.pid = -1;
  }
  return child;
}

// Waits for a spawned `holefill`; one that runs past `timeout` is killed and
// the test fails.
RunResult wait_holefill(const Spawned& child, std::chrono::seconds timeout) {
  RunResult result;
  if (child.pid < 0) return result;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int wstatus = 0;
  for (;;) {
    const pid_t done = ::waitpid(child.pid, &wstatus, WNOHANG);
    if (done == child.pid) break;
    if (done < 0) {
      ADD_FAILURE() << "waitpid failed: " << std::strerror(errno);
      return result;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(child.pid, SIGKILL);
      ::waitpid(child.pid, &wstatus, 0);
      ADD_FAILURE() << "holefill ran past " << timeout.count() << " s and was killed";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  result.status = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
  result.out = read_text(child.out_path);
  result.err = read_text(child.err_path);
  return result;
}

// Runs `holefill args...` in `cwd` (spawn_holefill, then wait_holefill).
RunResult run_holefill(const std::vector<std::string>& args, const fs::path& cwd, const fs::path& capture,
                       std::chrono::seconds timeout) {
  return wait_holefill(spawn_holefill(args, cwd, capture), timeout);
}

std::string describe(const RunResult& r) {
  return "exit " + std::to_string(r.status) + "\n--- stdout:\n" + r.out + "\n--- stderr:\n" + r.err;
}

// A fresh folder per test: work/ is the command's working folder and holds
// its inputs and outputs; capture/ holds the captured streams.
class TempFolder {
 public:
  explicit TempFolder(const std::string& tag) {
    root_ = fs::temp_directory_path() /
            ("holefill_cli_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(std::random_device{}()));
    fs::create_directories(root_ / "work");
    fs::create_directories(root_ / "capture");
  }
  ~TempFolder() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;

  fs::path work() const { return root_ / "work"; }
  fs::path capture() const { return root_ / "capture"; }

 private:
  fs::path root_;
};

class Cli : public ::testing::Test {
 protected:
  Cli()
      : folder_(std::string(::testing::UnitTest::GetInstance()->current_test_info()->test_suite_name()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name()) {}

  // A path in the test's working folder.
  fs::path at(const std::string& name) const { return folder_.work() / name; }
  std::string arg(const std::string& name) const { return at(name).string(); }

  Spawned spawn(const std::vector<std::string>& args) const {
    return spawn_holefill(args, folder_.work(), folder_.capture());
  }

  RunResult run(const std::vector<std::string>& args, std::chrono::seconds timeout = std::chrono::seconds(120)) const {
    return run_holefill(args, folder_.work(), folder_.capture(), timeout);
  }

  // Runs a command that must succeed.
  RunResult run_ok(const std::vector<std::string>& args) const {
    RunResult r = run(args);
    EXPECT_EQ(r.status, 0) << describe(r);
    return r;
  }

  TempFolder folder_;
};

// The error contract: `status`, and one line on stderr that starts with
// "holefill: " and contains each of `parts`. Off a terminal, the stages
// that finished before the failure may each have left their one line
// ("merge        2.10 s") before it; nothing else may be there.
void expect_error(const RunResult& r, int status, const std::vector<std::string>& parts) {
  EXPECT_EQ(r.status, status) << describe(r);
  EXPECT_TRUE(r.err.ends_with("\n")) << r.err;
  const std::size_t last = r.err.rfind('\n', r.err.size() >= 2 ? r.err.size() - 2 : 0);
  const std::string before = last == std::string::npos ? "" : r.err.substr(0, last + 1);
  const std::string error = last == std::string::npos ? r.err : r.err.substr(last + 1);
  EXPECT_TRUE(error.starts_with("holefill: ")) << r.err;
  static const std::regex stage_line(R"([a-z][a-z -]* +[0-9]+\.[0-9]{2} s)");
  std::istringstream lines(before);
  for (std::string line; std::getline(lines, line);)
    EXPECT_TRUE(std::regex_match(line, stage_line)) << "not a stage's line before the error: '" << line << "'\n"
                                                    << r.err;
  for (const std::string& part : parts)
    EXPECT_NE(error.find(part), std::string::npos) << "'" << part << "' not in: " << r.err;
}

// No partial output: `path` does not exist and its folder (if it exists)
// holds no temporary file of write_file_atomically (".tmp<pid>_<n>").
void expect_no_output(const fs::path& path) {
  EXPECT_FALSE(fs::exists(path)) << path;
  const fs::path dir = path.parent_path();
  if (!fs::is_directory(dir)) return;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << "left over: " << entry.path();
}

json parse_json(const RunResult& r) {
  try {
    return json::parse(r.out);
  } catch (const json::exception& e) {
    ADD_FAILURE() << "stdout is not JSON: " << e.what() << "\n" << r.out;
    return json::object();
  }
}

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

TEST_F(CliMessages, ExportVdbOfAVolumeBelowOpenVdbsVoxelNamesTheInput) {
  volume::write_volume(volume::Volume({4, 4, 4}, 1e-5, {0, 0, 0}, volume::Element::empty()), at("tiny.hfv"));
  const RunResult r = run({"export-vdb", arg("tiny.hfv"), "-o", arg("out.vdb")});
  expect_error(r, 2, {"tiny.hfv", "voxel size 1e-05 m", "below OpenVDB's smallest"});
  EXPECT_EQ(r.err.find("out.vdb"), std::string::npos) << r.err;
  expect_no_output(at("out.vdb"));
}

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
