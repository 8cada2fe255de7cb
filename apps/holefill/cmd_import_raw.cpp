// holefill import-raw: a volume from dense raw arrays (docs/hfv-format.md).
#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct ImportArgs {
  std::vector<int> dims;
  std::string states;
  std::optional<std::string> distance, weight, normals;
  std::string voxel = "1mm";
  std::string origin = "0,0,0";
  std::string output;
};

std::array<double, 3> parse_origin(const std::string& text) {
  std::array<double, 3> v{};
  std::size_t pos = 0;
  for (int i = 0; i < 3; ++i) {
    const std::size_t end = i < 2 ? text.find(',', pos) : text.size();
    if (end == std::string::npos) throw InputError("--origin: '" + text + "' is not X,Y,Z in metres");
    const char* first = text.data() + pos;
    const char* last = text.data() + end;
    const auto [ptr, ec] = std::from_chars(first, last, v[i]);
    if (first == last || ec != std::errc{} || ptr != last || !std::isfinite(v[i]))
      throw InputError("--origin: '" + text + "' is not X,Y,Z in metres");
    pos = end + 1;
  }
  return v;
}

const bool kRegistered = cli::register_command(
    {"import-raw", "Volume (.hfv) from dense raw arrays: uint8 states, float32 distance/weight/normals",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<ImportArgs>();
       app.add_option("--dims", args->dims, "X Y Z in voxels (x fastest, then y, then z)")->expected(3)->required();
       app.add_option("--states", args->states, "uint8 per voxel: 0 EMPTY, 1 UNSEEN, 2 SEEN")->required();
       app.add_option("--distance", args->distance, "float32 per voxel, voxel units, positive outside");
       app.add_option("--weight", args->weight, "float32 per voxel, >= 0");
       app.add_option("--normals", args->normals, "three float32 per voxel (unit vectors; zero = none)");
       app.add_option("--voxel", args->voxel, "voxel size, e.g. 0.0005, 0.5mm (default 1mm)");
       app.add_option("--origin", args->origin, "world position of voxel (0,0,0) in metres (default 0,0,0)");
       app.add_option("-o,--output", args->output, "output volume (.hfv)")->required();
       return [args] {
         const Dims dims{args->dims[0], args->dims[1], args->dims[2]};
         for (int d : args->dims)
           if (d < 1 || d > volume::kMaxDimension)
             throw InputError("--dims: " + std::to_string(d) + " not in [1, " + std::to_string(volume::kMaxDimension) +
                              "]");
         volume::RawFiles files{.states = args->states};
         if (args->distance) files.distance = *args->distance;
         if (args->weight) files.weight = *args->weight;
         if (args->normals) files.normals = *args->normals;
         const volume::Volume vol =
             volume::import_raw(files, dims, cli::parse_length_m(args->voxel, "--voxel"), parse_origin(args->origin));
         volume::write_volume(vol, args->output);
         const volume::VolumeStats stats = volume::volume_stats(vol);
         fmt::print("{}: {} x {} x {} voxels, {} EMPTY, {} UNSEEN, {} SEEN\n", args->output, dims.x, dims.y, dims.z,
                    stats.empty, stats.unseen, stats.seen);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
