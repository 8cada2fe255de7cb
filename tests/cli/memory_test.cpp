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

#include "core/core.h"
#include "io/io.h"
#include "volume/volume.h"

extern char** environ;

namespace holefill::test {
namespace {

namespace fs = std::filesystem;

const fs::path kBinary = fs::path(HOLEFILL_BINARY_DIR) / "holefill";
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

using CliMemory = Cli;

constexpr auto kFast = std::chrono::seconds(20);  // a refusal must come long before the work would end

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
  run_ok({"export-vdb", arg("v.hfv"), "-o", arg("v.vdb")});
  const std::vector<std::vector<std::string>> commands = {
      {"merge", kBunnyConf.string(), "--voxel", "2mm", "-o", arg("m.hfv")},
      {"reconstruct", kBunnyConf.string(), "--voxel", "2mm", "-o", arg("r.ply")},
      {"extract", arg("v.hfv"), "-o", arg("e.ply")},
      {"handles", arg("tet.ply")},
      {"holes", arg("v.hfv"), "--filled"},
      {"ops", arg("v.hfv"), "-o", arg("o.hfv"), "--ops", "erode:1"},
      {"slice", arg("v.hfv"), "--axis", "z", "--index", "0", "-o", arg("s.png")},
      {"import-vdb", arg("v.vdb"), "-o", arg("i.hfv")},
      {"export-vdb", arg("v.hfv"), "-o", arg("x.vdb")},
  };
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
