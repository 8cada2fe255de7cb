// holefill view: the volume viewer in the browser (thesis sections 3.2 and
// 3.4), served on 127.0.0.1 behind a random token until Ctrl-C.
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cli.h"
#include "merge/merge.h"
#include "merge_flags.h"
#include "pipeline/pipeline.h"
#include "scan/scan.h"
#include "serve_view.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct ViewArgs {
  std::string input;
  std::string voxel;
  cli::MergeFlags merge;
  int port = 0;
  bool open = false;
  int threads = 0;
};

// A volume file as it is, or scans aligned and merged as reconstruct does,
// the volume carrying the merge's evidence (for the 3D view's default mesh).
volume::Volume load(const ViewArgs& args) {
  const std::filesystem::path path = args.input;
  if (path.extension() != ".conf") {
    if (!args.voxel.empty()) throw InputError("--voxel: only for a .conf of scans, not a volume");
    return volume::read_volume(path);
  }
  if (args.voxel.empty()) throw InputError("--voxel: a .conf of scans needs a voxel size (e.g. --voxel 0.5mm)");
  pipeline::ReconstructOptions flags;
  flags.voxel_size_m = cli::parse_length_m(args.voxel, "--voxel");
  args.merge.apply(flags);
  merge::MergeOptions opts = pipeline::merge_options_for(flags);
  opts.threads = args.threads;
  opts.progress = cli::terminal_progress();
  flags.threads = args.threads;
  flags.progress = opts.progress;
  std::vector<scan::AlignedScan> scans = scan::load_scans(path, {}, opts.progress);
  return pipeline::align_and_merge(scans, pipeline::align_options_for(flags), opts).volume;
}

const bool kRegistered = cli::register_command(
    {"view", "Serve the volume viewer on 127.0.0.1: slices, selection, operators, undo, save, 3D mesh",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<ViewArgs>();
       app.add_option("VOLUME", args->input, "volume (.hfv), or scans (.conf) to merge first with --voxel")->required();
       app.add_option("--voxel", args->voxel, "with a .conf: voxel edge, metres or with a unit (0.5mm)");
       args->merge.add_to(app);
       app.add_option("--port", args->port, "port on 127.0.0.1, 0 = a free one (default 0)");
       app.add_flag("--open", args->open, "open the page in the default browser (xdg-open)");
       app.add_option("--threads", args->threads, "worker threads for sweeps, 0 = all cores (default 0)");
       return [args] {
         cli::require(cli::Feature::kViewer, "view");
         // Checked before a merge that may take a while.
         if (args->port < 0 || args->port > 65535)
           throw InputError(fmt::format("--port: {} not in [0, 65535]", args->port));
         if (args->threads < 0) throw InputError(fmt::format("--threads: {} < 0", args->threads));
         cli::take_stop_signals();  // before a merge starts worker threads
         return cli::serve_view(load(*args), args->input,
                                {.port = args->port, .open = args->open, .threads = args->threads});
       };
     }});

}  // namespace
}  // namespace holefill
