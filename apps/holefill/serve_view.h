#pragma once
// Serving a volume in the browser viewer until Ctrl-C: shared by
// `holefill view` and `holefill reconstruct --view`.
#include <optional>
#include <string>

#include "volume/volume.h"

namespace holefill::cli {

struct ServeOptions {
  int port = 0;       // [0, 65535], 0 = a free port
  bool open = false;  // run xdg-open on the URL
  int threads = 0;    // sweeps' worker threads, 0 = all cores
};

// Takes SIGINT and SIGTERM for the rest of the process: blocks them here
// (so in every thread started later, TBB's workers included) and waits for
// them in one thread. Until serve_view runs, such a signal ends the process
// at once (status 130, as an interrupted command); then it stops the
// server. Call first in a command, before any worker thread exists.
void take_stop_signals();

// Calls take_stop_signals() (if the command did not), then prints the URL (with its token) on stdout, serves on
// 127.0.0.1 with saves going below the current folder, and returns 0 once SIGINT or SIGTERM stopped the server.
// InputError for options out of range, IoError if the port cannot be bound.
int serve_view(volume::Volume volume, const std::string& name, const ServeOptions& opts);

}  // namespace holefill::cli
