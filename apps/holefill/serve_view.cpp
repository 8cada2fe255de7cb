#include "serve_view.h"

#if HOLEFILL_WITH_VIEWER
#include <fmt/format.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <mutex>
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

// The watcher's state: the server to stop, and the promise it keeps once it
// has stopped it (the server must outlive that call).
std::mutex watch_mutex;
web::Server* watched = nullptr;
std::promise<void>* stopped = nullptr;
bool signals_taken = false;

}  // namespace

void take_stop_signals() {
  std::lock_guard lock(watch_mutex);
  if (signals_taken) return;
  signals_taken = true;
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  // Detached: it may still wait in sigwait when the process exits.
  std::thread([signals] {
    for (;;) {
      int sig = 0;
      if (sigwait(&signals, &sig) != 0) continue;
      std::lock_guard lock(watch_mutex);
      if (!watched) {
        remove_temporary_files();  // as main()'s handler does for the other commands
        std::fputs("holefill: interrupted\n", stderr);
        std::_Exit(130);
      }
      watched->stop();
      stopped->set_value();
      watched = nullptr;
      return;
    }
  }).detach();
}

int serve_view(volume::Volume volume, const std::string& name, const ServeOptions& opts) {
  if (opts.port < 0 || opts.port > 65535) throw InputError(fmt::format("--port: {} not in [0, 65535]", opts.port));
  if (opts.threads < 0) throw InputError(fmt::format("--threads: {} < 0", opts.threads));
  // No work in a signal handler: one thread takes the signals with
  // sigwait and stops the server.
  take_stop_signals();
  const std::filesystem::path root = std::filesystem::current_path();
  view::Session session(std::move(volume), {.root = root, .threads = opts.threads});
  web::Server server(session, {.port = opts.port});
  const Dims d = session.dims();
  std::printf("holefill view: %s (%d x %d x %d voxels)\n", name.c_str(), d.x, d.y, d.z);
  std::printf("serving on %s\n", server.url().c_str());
  std::printf("saves go below %s; Ctrl-C stops\n", root.string().c_str());
  std::fflush(stdout);
  if (opts.open) open_browser(server.url());

  std::promise<void> done;
  {
    std::lock_guard lock(watch_mutex);
    watched = &server;
    stopped = &done;
  }
  server.run();
  // run() returns only after stop(), which only the watcher calls; wait
  // until that call has returned before the server goes.
  done.get_future().wait();
  const view::Summary last = session.summary();
  if (last.unsaved)
    std::fprintf(stderr,
                 "holefill view: the volume's edits since it was last saved (%zu step(s) in the log) are discarded; "
                 "nothing was written\n",
                 last.log.size());
  std::printf("holefill view: stopped\n");
  return 0;
}

}  // namespace holefill::cli

#else

#include "cli.h"

// A build without the viewer (HOLEFILL_WITH_VIEWER): the commands refuse
// with cli::require before they get here.
namespace holefill::cli {

void take_stop_signals() { require(Feature::kViewer, "view"); }

// NOLINTNEXTLINE(performance-unnecessary-value-param): serve_view.h's signature, which moves the volume in
int serve_view(volume::Volume /*volume*/, const std::string& /*name*/, const ServeOptions& /*opts*/) {
  return missing_feature(Feature::kViewer, "view");
}

}  // namespace holefill::cli
#endif
