// holefill import-vri: VRIP's run-length volume (.vri) as a holefill volume
// (.hfv); the mapping of VRIP's value and weight is in docs/formats.md.
#include <memory>
#include <optional>
#include <string>

#include "cli.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct ImportVriArgs {
  std::string input;
  std::string output;
  std::optional<std::string> ramp;
};

const bool kRegistered = cli::register_command(
    {"import-vri", "Volume (.hfv) from VRIP's run-length volume (.vri)", [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<ImportVriArgs>();
       app.add_option("VRI", args->input, "VRIP volume (.vri)")->required();
       app.add_option("-o,--output", args->output, "output volume (.hfv)")->required();
       app.add_option("--ramp-width", args->ramp,
                      "full width of VRIP's value ramp, e.g. 3mm (default: 6 voxels, as vripnew at 0.5, 1, 2 mm)");
       return [args] {
         volume::VriOptions opts;
         if (args->ramp) opts.ramp_width_m = cli::parse_length_m(*args->ramp, "--ramp-width");
         cli::check_output_path(args->output, "-o", {".hfv"}, false);
         const volume::Volume vol = volume::read_vri(args->input, opts);
         volume::write_volume(vol, args->output);
         cli::print_written_volume(vol, args->output);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
