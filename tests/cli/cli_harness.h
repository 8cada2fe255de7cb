#pragma once
// The harness of the command-line tests: the real `holefill` binary run in
// a fresh temporary folder with posix_spawn, its stdout, stderr and exit
// status captured, and the checks they share (expect_error,
// expect_no_output, parse_json). Included by each test program of
// tests/cli.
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
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

extern char** environ;

namespace holefill::test {

namespace fs = std::filesystem;
using nlohmann::json;

inline const fs::path kBinary = fs::path(HOLEFILL_BINARY_DIR) / "holefill";
inline const fs::path kBunnyMesh = fs::path(HOLEFILL_DATA_DIR) / "bunny/reconstruction/bun_zipper.ply";
inline const fs::path kBunnyConf = fs::path(HOLEFILL_DATA_DIR) / "bunny/scans/bun.conf";

struct RunResult {
  int status = -1;  // exit status; 128 + signal if killed
  std::string out;  // stdout
  std::string err;  // stderr
};

inline std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_text(const fs::path& path, std::string_view text) {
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
inline Spawned spawn_holefill(const std::vector<std::string>& args, const fs::path& cwd, const fs::path& capture) {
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
inline RunResult wait_holefill(const Spawned& child, std::chrono::seconds timeout) {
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

inline std::string describe(const RunResult& r) {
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
inline void expect_error(const RunResult& r, int status, const std::vector<std::string>& parts) {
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
inline void expect_no_output(const fs::path& path) {
  EXPECT_FALSE(fs::exists(path)) << path;
  const fs::path dir = path.parent_path();
  if (!fs::is_directory(dir)) return;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << "left over: " << entry.path();
}

// Width and height from a PNG's IHDR chunk, or nothing if the file does not
// start with the PNG signature and an IHDR chunk.
inline std::optional<std::pair<std::uint32_t, std::uint32_t>> png_size(const fs::path& path) {
  const std::string bytes = read_text(path);
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() < 33 || std::memcmp(bytes.data(), kSignature, 8) != 0 || bytes.compare(12, 4, "IHDR") != 0)
    return std::nullopt;
  auto be32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
    return v;
  };
  return std::pair{be32(16), be32(20)};
}

inline json parse_json(const RunResult& r) {
  try {
    return json::parse(r.out);
  } catch (const json::exception& e) {
    ADD_FAILURE() << "stdout is not JSON: " << e.what() << "\n" << r.out;
    return json::object();
  }
}

}  // namespace holefill::test
