// holefill ops: apply a recipe of the thesis operators to a volume.
#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "ops/ops.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct OpsArgs {
  std::string input;
  std::string output;
  std::string recipe;
  std::optional<std::string> box;
  float tolerance_deg = 22.5f;
  int threads = 0;
};

const bool kRegistered = cli::register_command(
    {"ops", "Erode, dilate, expand, erode-all, dilate-all a volume (.hfv), optionally in a box",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<OpsArgs>();
       app.add_option("IN", args->input, "input volume (.hfv)")->required();
       app.add_option("-o,--output", args->output, "output volume (.hfv)")->required();
       app.add_option("--ops", args->recipe, "recipe, e.g. erode:2,dilate:2,expand:1")->required();
       app.add_option("--box", args->box, "x0:x1,y0:y1,z0:z1: only these voxels may change (inclusive)");
       app.add_option("--tolerance", args->tolerance_deg,
                      "expand: max deviation from 90 degrees, in (0, 90] (default 22.5)");
       app.add_option("--threads", args->threads, "threads, 0 = all cores (default 0)");
       return [args] {
         std::vector<ops::Step> steps;
         try {
           steps = ops::parse_recipe(args->recipe);
         } catch (const InputError& e) {
           // The library names the recipe and the step; the user needs the option too.
           throw InputError(std::string("--ops: ") + e.what());
         }
         if (!(args->tolerance_deg > 0 && args->tolerance_deg <= 90))
           throw InputError(fmt::format("--tolerance: {} not in (0, 90] degrees", args->tolerance_deg));
         if (args->threads < 0) throw InputError("--threads: " + std::to_string(args->threads) + " < 0");
         volume::Volume vol = volume::read_volume(args->input);
         ops::SweepOptions opts{.expand_tolerance_deg = args->tolerance_deg, .threads = args->threads};
         if (args->box) {
           const Box box = cli::parse_box(*args->box, "--box");
           const Dims d = vol.dims();
           if (intersect(box, Box::of(d)).is_empty())
             throw InputError("--box: '" + *args->box + "' does not meet the volume (dims " + std::to_string(d.x) +
                              "x" + std::to_string(d.y) + "x" + std::to_string(d.z) + ")");
           opts.box = box;
         }
         std::int64_t total = 0;
         const auto start = std::chrono::steady_clock::now();
         for (const ops::Step& step : steps) {
           const auto t0 = std::chrono::steady_clock::now();
           std::int64_t changed = 0;
           for (int i = 0; i < step.sweeps; ++i) changed += ops::sweep(vol, step.op, opts).voxels_changed;
           const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0;
           fmt::print("{:<14} {:>12} voxels changed  {:8.3f} s\n", ops::format_recipe({&step, 1}), changed,
                      dt.count());
           total += changed;
         }
         const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - start;
         fmt::print("{:<14} {:>12} voxels changed  {:8.3f} s\n", "total", total, dt.count());
         volume::write_volume(vol, args->output);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
