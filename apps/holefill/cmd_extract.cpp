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
};

// Checks, before the long work, that `path` (the value of `option`) can be
// written: its extension is one of `extensions` (lower case, with the dot;
// case-insensitive match) and its folder is an existing, writable folder.
// Like the other single-output commands (fill-fan, synth), extract creates
// no folders; only reconstruct, whose default output is out/, does.
// InputError for the extension, IoError for the folder, both naming the
// option and the path.
void check_output(const std::filesystem::path& path, std::string_view option,
                  std::initializer_list<std::string_view> extensions) {
  namespace fs = std::filesystem;
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end())
    throw InputError(fmt::format("{}: '{}': the extension must be {}", option, path.string(),
                                 fmt::join(extensions, " or ")));
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw IoError(fmt::format("{}: '{}' is a folder", option, path.string()));
  const fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  if (!fs::is_directory(dir, ec))
    throw IoError(fmt::format("{}: '{}': folder '{}' does not exist or is not a folder", option,
                              path.string(), dir.string()));
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw IoError(fmt::format("{}: '{}': folder '{}' is not writable: {}", option, path.string(),
                              dir.string(), std::strerror(errno)));
}

const bool kRegistered = cli::register_command(
    {"extract", "Mesh of a volume by marching cubes, hole-filled (vrip) or not (none)",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<ExtractArgs>();
       app.add_option("VOL", args->volume, "input volume (.hfv)")->required();
       app.add_option("-o,--output", args->output, "output mesh (.ply or .obj)")->required();
       app.add_option("--fill", args->fill,
                      "vrip: UNSEEN inside and EMPTY outside, always closed (default); "
                      "none: SEEN distances only");
       app.add_option("--threads", args->threads, "worker threads, 0 = all cores (default)");
       app.add_flag("--json", args->json, "print the topology report as one JSON object");
       return [args] {
         extract::ExtractOptions opts;
         opts.fill = extract::parse_fill(args->fill, "--fill");
         if (args->threads < 0)
           throw InputError("--threads: " + std::to_string(args->threads) + " is negative");
         opts.threads = args->threads;
         opts.progress = cli::terminal_progress();
         check_output(args->output, "-o", {".ply", ".obj"});
         const volume::Volume vol = volume::read_volume(args->volume);
         const Mesh mesh = extract::extract_mesh(vol, opts);
         io::write_mesh(mesh, args->output);
         const mesh::TopologyReport report = mesh::topology_report(mesh);
         if (args->json)
           std::cout << cli::report_json(report).dump(2) << "\n";
         else
           std::cout << cli::report_table(report);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
