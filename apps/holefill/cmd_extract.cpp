// holefill extract: the mesh of a volume by marching cubes, with VRIP's hole
// filler (closed) or without it (boundaries where the scans had holes).
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <iostream>
#include <memory>
#include <string>
#include <string_view>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli.h"
#include "extract/extract.h"
#include "io/io.h"
#include "mesh/mesh.h"
#include "report.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct ExtractArgs {
  std::string volume;
  std::string output;
  std::string fill = "vrip";
  int threads = 0;
  bool json = false;
  cli::MemoryLimit memory;  // --max-memory
};

const bool kRegistered = cli::register_command(
    {"extract", "Mesh of a volume by marching cubes, hole-filled (vrip) or not (none)",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<ExtractArgs>();
       app.add_option("VOL", args->volume, "input volume (.hfv, or VRIP's .vri)")->required();
       app.add_option("-o,--output", args->output, "output mesh (.ply, .obj, .off, .stl)")->required();
       app.add_option("--fill", args->fill,
                      "vrip: UNSEEN inside and EMPTY outside, always closed (default); "
                      "none: SEEN distances only");
       app.add_option("--threads", args->threads, "worker threads, 0 = all cores (default)");
       app.add_flag("--json", args->json, "print the topology report as one JSON object");
       args->memory.add_to(app);
       return [args] {
         const std::uint64_t limit = args->memory.bytes();
         extract::ExtractOptions opts;
         opts.fill = extract::parse_fill(args->fill, "--fill");
         if (args->threads < 0) throw InputError("--threads: " + std::to_string(args->threads) + " is negative");
         opts.threads = args->threads;
         opts.progress = cli::terminal_progress();
         cli::check_output_path(args->output, "-o", io::kMeshExtensions, false);
         const volume::Volume vol = volume::read_volume(args->volume);
         const Dims d = vol.dims();
         const extract::ExtractEstimate e = extract::estimate_extract_memory(vol, opts);
         check_memory(e.bytes, limit, "extract",
                      fmt::format("slabs of {} x {} voxels, a mesh of about {} vertices and {} faces", d.x, d.y,
                                  e.crossed_edges, e.faces));
         // No edge crosses the surface and no SEEN voxel could put a
         // vertex on one: the mesh is empty, whatever the grid's size
         // (marching cubes would still visit every cell).
         const bool is_empty = e.crossed_edges == 0 && volume::volume_stats(vol).seen == 0;
         const Mesh mesh = is_empty ? Mesh{} : extract::extract_mesh(vol, opts);
         io::write_mesh(mesh, args->output);
         cli::print_report(mesh::topology_report(mesh), args->json);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
