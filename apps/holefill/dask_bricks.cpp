#include "dask_bricks.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

extern char** environ;

namespace holefill::cli {
namespace {

// The folder that holds holefill_distributed.py and the holefill module:
// build/python beside a binary in the build tree, else the installed one
// (HOLEFILL_PYTHON_DIR, relative to the prefix above bin/).
std::filesystem::path python_dir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw IoError("reconstruct --bricks: cannot find this program's folder: " + ec.message());
  for (const std::filesystem::path& dir :
       {exe.parent_path() / "python", exe.parent_path().parent_path() / HOLEFILL_PYTHON_DIR})
    if (std::filesystem::exists(dir / "holefill_distributed.py", ec)) return dir;
  throw IoError(fmt::format(
      "reconstruct --bricks: holefill_distributed.py is neither in {} nor in {} (holefill was "
      "built without its Python module?)",
      (exe.parent_path() / "python").string(), (exe.parent_path().parent_path() / HOLEFILL_PYTHON_DIR).string()));
}

// The error the driver recorded, thrown as the kind it was.
[[noreturn]] void rethrow(const nlohmann::json& error) {
  const std::string type = error.value("type", ""), message = error.value("message", "");
  if (type == "InputError") throw InputError(message);
  if (type == "IoError") throw IoError(message);
  if (type == "NumericError") throw NumericError(message);
  if (type == "ResourceError") throw ResourceError(message);
  throw std::runtime_error(fmt::format("reconstruct --bricks: a brick failed: {}: {}", type, message));
}

}  // namespace

int local_workers(const DaskOptions& options) {
  if (options.workers > 0) return options.workers;
  const long cores = ::sysconf(_SC_NPROCESSORS_ONLN);
  return cores > 0 ? static_cast<int>(cores) : 1;
}

bricks::RunBricks dask_runner(const DaskOptions& options, BrickFigures& figures, ProgressFn progress) {
  return [options, &figures, progress](const std::filesystem::path& plan,
                                       std::span<const std::filesystem::path> outputs) {
    const std::filesystem::path folder = python_dir();
    const std::filesystem::path job = plan.parent_path() / "job.json";
    const std::filesystem::path result = plan.parent_path() / "job.result.json";
    nlohmann::json j;
    j["plan"] = plan.string();
    j["outputs"] = nlohmann::json::array();
    for (const auto& out : outputs) j["outputs"].push_back(out.string());
    write_file_atomically(job, [&](std::ostream& out) { out << j.dump() << "\n"; });

    std::vector<std::string> args{HOLEFILL_PYTHON_EXECUTABLE, "-m", "holefill_distributed", "run-bricks", job.string()};
    if (!options.scheduler.empty()) args.insert(args.end(), {"--scheduler", options.scheduler});
    if (options.workers > 0) args.insert(args.end(), {"--workers", std::to_string(options.workers)});
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    // The environment, with the module's folder first on PYTHONPATH.
    std::vector<std::string> env_strings;
    const char* old_path = std::getenv("PYTHONPATH");
    env_strings.push_back("PYTHONPATH=" + folder.string() + (old_path && *old_path ? ":" + std::string(old_path) : ""));
    for (char** e = environ; *e; ++e)
      if (std::strncmp(*e, "PYTHONPATH=", 11) != 0) env_strings.emplace_back(*e);
    std::vector<char*> envp;
    for (std::string& e : env_strings) envp.push_back(e.data());
    envp.push_back(nullptr);

    int pipe_fds[2];
    if (::pipe(pipe_fds) != 0) throw IoError(std::string("reconstruct --bricks: pipe: ") + std::strerror(errno));
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
    posix_spawn_file_actions_addclose(&actions, pipe_fds[1]);
    pid_t pid = 0;
    const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data());
    posix_spawn_file_actions_destroy(&actions);
    ::close(pipe_fds[1]);
    if (spawned != 0) {
      ::close(pipe_fds[0]);
      throw IoError(fmt::format("reconstruct --bricks: cannot start {}: {}", args[0], std::strerror(spawned)));
    }
    // "bricks DONE TOTAL" lines, as bricks finish, until the driver ends.
    if (progress) progress("merge bricks", 0.0);
    std::FILE* lines = ::fdopen(pipe_fds[0], "r");
    char line[256];
    while (lines && std::fgets(line, sizeof line, lines)) {
      int done = 0, total = 0;
      if (std::sscanf(line, "bricks %d %d", &done, &total) == 2 && total > 0 && progress)
        progress("merge bricks", static_cast<double>(done) / total);
    }
    if (lines) std::fclose(lines);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    std::ifstream in(result);
    if (!in) {
      throw std::runtime_error(
          fmt::format("reconstruct --bricks: the brick driver ({} -m holefill_distributed) {} "
                      "without a result; its messages are above",
                      args[0],
                      WIFEXITED(status) ? fmt::format("exited with status {}", WEXITSTATUS(status))
                                        : fmt::format("was killed by signal {}", WTERMSIG(status))));
    }
    const nlohmann::json record = nlohmann::json::parse(in, nullptr, false);
    if (record.is_discarded() || !record.is_object())
      throw std::runtime_error("reconstruct --bricks: " + result.string() + " is not the driver's JSON");
    if (record.contains("error")) rethrow(record["error"]);
    const nlohmann::json brick_list = record.value("bricks", nlohmann::json::array());
    const nlohmann::json workers = record.value("workers", nlohmann::json::object());
    for (const nlohmann::json& b : brick_list) {
      figures.seconds.push_back(b.value("seconds", 0.0));
      figures.worker.push_back(b.value("worker", std::string()));
    }
    for (const auto& [worker, peak] : workers.items()) figures.worker_peak_mb[worker] = peak.get<double>();
  };
}

}  // namespace holefill::cli
