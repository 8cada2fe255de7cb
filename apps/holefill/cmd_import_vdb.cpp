// holefill import-vdb: an OpenVDB file (.vdb) as a holefill volume (.hfv):
// the grids export-vdb writes, or another tool's level set (src/vdb/vdb.h).
#include <fmt/format.h>

#include <memory>
#include <string>

#include "cli.h"
#include "vdb/vdb.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct ImportVdbArgs {
  std::string input;
  std::string output;
  cli::MemoryLimit memory;  // --max-memory
};

const bool kRegistered = cli::register_command(
    {"import-vdb", "Volume (.hfv) from OpenVDB grids (.vdb): export-vdb's, or another tool's level set",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<ImportVdbArgs>();
       app.add_option("VDB", args->input, "OpenVDB file (.vdb)")->required();
       app.add_option("-o,--output", args->output, "output volume (.hfv)")->required();
       args->memory.add_to(app);
       return [args] {
         cli::check_output_path(args->output, "-o", {".hfv"}, false);
         const volume::Volume vol = vdb::read_vdb(args->input, {.max_memory_bytes = args->memory.bytes()});
         volume::write_volume(vol, args->output);
         const volume::VolumeStats stats = volume::volume_stats(vol);
         const Dims d = vol.dims();
         fmt::print("{}: {} x {} x {} voxels of {:.4g} mm, {} EMPTY, {} UNSEEN, {} SEEN\n", args->output, d.x, d.y, d.z,
                    vol.voxel_size_m() * 1000, stats.empty, stats.unseen, stats.seen);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
