// holefill import-vdb: an OpenVDB file (.vdb) as a holefill volume (.hfv):
// the grids export-vdb writes, or another tool's level set (src/vdb/vdb.h).
// A build without OpenVDB (HOLEFILL_WITH_VDB) keeps the command and its
// options, and refuses to run it.
// holefill parses the command and runs it in holefill-vdb (cli::run_tool),
// built from this file with HOLEFILL_VDB_TOOL, the only program that loads
// OpenVDB.
#include <memory>
#include <string>

#include "cli.h"
#include "volume/volume.h"
#if HOLEFILL_WITH_VDB && HOLEFILL_VDB_TOOL
#include "vdb/vdb.h"
#endif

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
#if !HOLEFILL_WITH_VDB
         return cli::missing_feature(cli::Feature::kVdb, "import-vdb");
#elif !HOLEFILL_VDB_TOOL
         (void)args;
         return cli::run_tool("holefill-vdb");  // the one program that loads OpenVDB
#else
         cli::check_output_path(args->output, "-o", {".hfv"}, false);
         const volume::Volume vol = vdb::read_vdb(args->input, {.max_memory_bytes = args->memory.bytes()});
         volume::write_volume(vol, args->output);
         cli::print_written_volume(vol, args->output);
         return 0;
#endif
       };
     }});

}  // namespace
}  // namespace holefill
