// holefill export-vdb: a volume as OpenVDB grids (.vdb) for Houdini, Blender
// and other OpenVDB tools; the grids are described in src/vdb/vdb.h and
// docs/formats.md. A build without OpenVDB (HOLEFILL_WITH_VDB) keeps the
// command and its options, and refuses to run it.
// holefill parses the command and runs it in holefill-vdb (cli::run_tool),
// built from this file with HOLEFILL_VDB_TOOL, the only program that loads
// OpenVDB.
#include <fmt/format.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "cli.h"
#include "volume/volume.h"
#if HOLEFILL_WITH_VDB && HOLEFILL_VDB_TOOL
#include "vdb/vdb.h"
#endif

namespace holefill {
namespace {

struct ExportVdbArgs {
  std::string volume;
  std::string output;
  std::string compression = "blosc";
  bool half = false;
  cli::MemoryLimit memory;  // --max-memory
};

#if HOLEFILL_WITH_VDB && HOLEFILL_VDB_TOOL
vdb::Compression parse_compression(const std::string& text) {
  if (text == "blosc") return vdb::Compression::kBlosc;
  if (text == "zip") return vdb::Compression::kZip;
  if (text == "none") return vdb::Compression::kNone;
  throw InputError("--compression: '" + text + "' is not one of blosc, zip, none");
}
#endif

const bool kRegistered = cli::register_command(
    {"export-vdb", "OpenVDB grids (.vdb) of a volume: level set \"surface\", \"state\", \"weight\", \"normal\"",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<ExportVdbArgs>();
       app.add_option("VOL", args->volume, "input volume (.hfv, or VRIP's .vri)")->required();
       app.add_option("-o,--output", args->output, "output file (.vdb)")->required();
       app.add_option("--compression", args->compression, "blosc (default), zip or none");
       app.add_flag("--half", args->half,
                    "store distances as 16-bit floats too, as normals always are (distances then read back only to "
                    "within 1/64 voxel)");
       args->memory.add_to(app);
       return [args] {
#if !HOLEFILL_WITH_VDB
         return cli::missing_feature(cli::Feature::kVdb, "export-vdb");
#elif !HOLEFILL_VDB_TOOL
         (void)args;
         return cli::run_tool("holefill-vdb");  // the one program that loads OpenVDB
#else
         const std::uint64_t limit = args->memory.bytes();
         const vdb::VdbOptions opts{.compression = parse_compression(args->compression), .half_float = args->half};
         cli::check_output_path(args->output, "-o", {".vdb"}, false);
         const volume::Volume vol = volume::read_volume(args->volume);
         // write_vdb's message for this names its output; it is the input's.
         if (!(vol.voxel_size_m() >= vdb::kMinVoxelSizeM))
           throw InputError(fmt::format("{}: voxel size {:g} m is below OpenVDB's smallest, {:.6g} m", args->volume,
                                        vol.voxel_size_m(), vdb::kMinVoxelSizeM));
         {
           const Dims d = vol.dims();
           check_memory(vdb::estimate_write_memory(vol), limit, "export-vdb",
                        fmt::format("OpenVDB trees of '{}', {} x {} x {} voxels, {} SEEN", args->volume, d.x, d.y, d.z,
                                    volume::volume_stats(vol).seen));
         }
         const auto start = std::chrono::steady_clock::now();
         vdb::write_vdb(vol, args->output, opts);
         const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
         const Dims d = vol.dims();
         fmt::print("{}: {} x {} x {} voxels of {:.4g} mm, {:.2f} MB, written in {:.2f} s\n", args->output, d.x, d.y,
                    d.z, vol.voxel_size_m() * 1000, static_cast<double>(std::filesystem::file_size(args->output)) / 1e6,
                    seconds);
         return 0;
#endif
       };
     }});

}  // namespace
}  // namespace holefill
