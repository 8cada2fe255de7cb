// holefill export-raw: dense raw arrays of a volume (docs/hfv-format.md).
#include <memory>
#include <optional>
#include <string>

#include "cli.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct ExportArgs {
  std::string volume;
  std::string states;
  std::optional<std::string> distance, weight, normals;
};

const bool kRegistered = cli::register_command(
    {"export-raw", "Dense raw arrays of a volume: uint8 states, float32 distance/weight/normals",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<ExportArgs>();
       app.add_option("VOL", args->volume, "input volume (.hfv, or VRIP's .vri)")->required();
       app.add_option("--states", args->states, "uint8 per voxel: 0 EMPTY, 1 UNSEEN, 2 SEEN")->required();
       app.add_option("--distance", args->distance, "float32 per voxel, voxel units (0 where not SEEN)");
       app.add_option("--weight", args->weight, "float32 per voxel (0 where not SEEN)");
       app.add_option("--normals", args->normals, "three float32 per voxel (0 where none)");
       return [args] {
         cli::check_distinct_outputs({{"--states", args->states},
                                      {"--distance", args->distance.value_or("")},
                                      {"--weight", args->weight.value_or("")},
                                      {"--normals", args->normals.value_or("")}});
         const volume::Volume vol = volume::read_volume(args->volume);
         volume::RawFiles files{.states = args->states};
         if (args->distance) files.distance = *args->distance;
         if (args->weight) files.weight = *args->weight;
         if (args->normals) files.normals = *args->normals;
         volume::export_raw(vol, files);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
