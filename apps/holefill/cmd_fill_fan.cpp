// holefill fill-fan: close every hole of a mesh with triangle fans
// (Firestone's mesh-domain filler) and write the closed, manifold result.
#include <cctype>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli.h"
#include "io/io.h"
#include "mesh/mesh.h"
#include "report.h"

namespace holefill {
namespace {

struct FillFanArgs {
  std::string input;
  std::string output;
  std::size_t min_component_faces = mesh::FanFillOptions{}.min_component_faces;
  bool json = false;
};

nlohmann::json stats_json(const mesh::FanFillStats& s) {
  return {{"removed_faces", s.removed_faces},
          {"filled_holes", s.filled_holes},
          {"added_vertices", s.added_vertices},
          {"split_vertices", s.split_vertices}};
}

const bool kRegistered = cli::register_command(
    {"fill-fan", "Close every hole with a triangle fan; the output is closed and manifold",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<FillFanArgs>();
       app.add_option("IN", args->input, "input mesh (.ply, .obj, .off, .stl)")->required();
       app.add_option("-o,--output", args->output, "output mesh (.ply, .obj, .off, .stl)")->required();
       app.add_option("--min-component-faces", args->min_component_faces,
                      "edge-connected pieces with fewer faces are dropped as debris (>= 1)")
           ->capture_default_str();
       app.add_flag("--json", args->json, "print one JSON object instead of tables");
       return [args] {
         if (args->min_component_faces < 1)
           throw InputError("--min-component-faces: " + std::to_string(args->min_component_faces) + " not >= 1");
         // Fail before the work, not after it.
         if (!io::mesh_format_of(args->output))
           throw InputError(args->output + ": unknown mesh file extension '" +
                            std::filesystem::path(args->output).extension().string() +
                            "' (use .ply, .obj, .off or .stl)");
         const Mesh input = io::read_mesh(args->input);
         const mesh::TopologyReport before = mesh::topology_report(input);
         const mesh::FanFillResult result = mesh::fill_fan(input, {.min_component_faces = args->min_component_faces});
         const mesh::TopologyReport after = mesh::topology_report(result.mesh);
         io::write_mesh(result.mesh, args->output);
         if (args->json) {
           const nlohmann::json j = {{"input", args->input},
                                     {"output", args->output},
                                     {"before", cli::report_json(before)},
                                     {"after", cli::report_json(after)},
                                     {"fill", stats_json(result.stats)}};
           std::cout << j.dump(2) << "\n";
         } else {
           const mesh::FanFillStats& s = result.stats;
           std::cout << "Before (" << args->input << ")\n"
                     << cli::report_table(before) << "\nFill\n"
                     << "Removed faces            " << s.removed_faces << "\n"
                     << "Filled holes             " << s.filled_holes << "\n"
                     << "Added vertices           " << s.added_vertices << "\n"
                     << "Split vertices           " << s.split_vertices << "\n"
                     << "\nAfter (" << args->output << ")\n"
                     << cli::report_table(after);
         }
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
