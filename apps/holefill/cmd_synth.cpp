// holefill synth: a synthetic volume of an implicit shape seen by a virtual
// orthographic scanner (SEEN band, carved EMPTY, UNSEEN inside and in pockets).
#include <cmath>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli.h"
#include "shapes/shapes.h"
#include "synth/synth.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct SynthArgs {
  std::string shape;
  std::string output;
  std::string voxel = "0.05";
  int views = 26;
  float noise = 0.0f;
  std::uint32_t seed = 1;
  int margin = 4;
  float ramp_voxels = 3.0f;
  float scale = 1.0f;
};

const bool kRegistered = cli::register_command(
    {"synth", "Synthetic volume of a shape seen from N views (sphere, torus, double-torus, ...)",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<SynthArgs>();
       app.add_option("SHAPE", args->shape,
                      "sphere, torus, double-torus, triple-torus, pocket-sphere, cylinder, box or statue (the last "
                      "three stand upright on a flat bottom, world +y up)")
           ->required();
       app.add_option("-o,--output", args->output, "output volume (.hfv)")->required();
       app.add_option("--voxel", args->voxel, "voxel size in metres, the shape being of unit scale (default 0.05)");
       app.add_option("--views", args->views, "views spread evenly on a sphere, [1, 1000] (default 26)");
       app.add_option("--noise", args->noise,
                      "probability of EMPTY/UNSEEN flips near their boundary, [0, 1] (default 0)");
       app.add_option("--seed", args->seed, "noise seed (default 1)");
       app.add_option("--margin", args->margin, "voxels of outside around the shape, [1, 64] (default 4)");
       app.add_option("--ramp-voxels", args->ramp_voxels, "half-width of the SEEN band, [1, 16] (default 3)");
       app.add_option("--scale", args->scale, "shape scale in metres (default 1)");
       return [args] {
         // The library checks these too, naming its fields; here they are named by their flags.
         if (args->views < 1 || args->views > 1000)
           throw InputError(fmt::format("--views: {} not in [1, 1000]", args->views));
         if (!(args->noise >= 0 && args->noise <= 1))
           throw InputError(fmt::format("--noise: {} not in [0, 1]", args->noise));
         if (args->margin < 1 || args->margin > 64)
           throw InputError(fmt::format("--margin: {} not in [1, 64]", args->margin));
         if (!(args->scale > 0) || !std::isfinite(args->scale))
           throw InputError(fmt::format("--scale: {} is not a finite length > 0 (metres)", args->scale));
         if (!(args->ramp_voxels >= 1 && args->ramp_voxels <= 16))
           throw InputError(fmt::format("--ramp-voxels: {} not in [1, 16]", args->ramp_voxels));
         synth::SynthOptions opts;
         opts.shape = shapes::parse_kind(args->shape);
         opts.voxel = cli::float_length_m(cli::parse_length_m(args->voxel, "--voxel"), args->voxel, "--voxel");
         opts.views = args->views;
         opts.noise = args->noise;
         opts.seed = args->seed;
         opts.margin = args->margin;
         opts.ramp_voxels = args->ramp_voxels;
         opts.scale = args->scale;
         opts.progress = cli::terminal_progress();
         volume::write_volume(synth::synthesize(opts), args->output);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
