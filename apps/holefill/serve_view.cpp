#include "serve_view.h"

#include <fmt/format.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>

#include <cstdio>
#include <filesystem>
#include <thread>

#include "view/view.h"
#include "web/server.h"

extern char** environ;

namespace holefill::cli {

namespace {

// Best effort: a desktop without xdg-open still has the printed URL.
void open_browser(const std::string& url) {
  const char* argv[] = {"xdg-open", url.c_str(), nullptr};
  pid_t pid = 0;
  if (posix_spawnp(&pid, "xdg-open", nullptr, nullptr, const_cast<char**>(argv), environ) != 0)
    std::fprintf(stderr, "holefill view: could not run xdg-open; open the URL above\n");
}

}  // namespace

int serve_view(volume::Volume volume, const std::string& name, const ServeOptions& opts) {
  if (opts.port < 0 || opts.port > 65535) throw InputError(fmt::format("--port: {} not in [0, 65535]", opts.port));
  if (opts.threads < 0) throw InputError(fmt::format("--threads: {} < 0", opts.threads));
  const std::filesystem::path root = std::filesystem::current_path();
  view::Session session(std::move(volume), {.root = root, .threads = opts.threads});

  // SIGINT and SIGTERM are taken by one thread with sigwait, which stops
  // the server: no work in a signal handler. They are blocked before the
  // server starts its threads, which inherit the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  web::Server server(session, {.port = opts.port});
  const Dims d = session.dims();
  std::printf("holefill view: %s (%d x %d x %d voxels)\n", name.c_str(), d.x, d.y, d.z);
  std::printf("serving on %s\n", server.url().c_str());
  std::printf("saves go below %s; Ctrl-C stops\n", root.string().c_str());
  std::fflush(stdout);
  if (opts.open) open_browser(server.url());

  std::thread watcher([&server, signals] {
    int sig = 0;
    sigwait(&signals, &sig);
    server.stop();
  });
  server.run();
  // run() returns only after stop(), which only the watcher calls.
  watcher.join();
  std::printf("holefill view: stopped\n");
  return 0;
}

}  // namespace holefill::cli
