// holefill stats: the topology report of a mesh.
#include <iostream>
#include <memory>
#include <string>

#include "cli.h"
#include "io/io.h"
#include "mesh/mesh.h"
#include "report.h"

namespace holefill {
namespace {

struct StatsArgs {
  std::string mesh;
  bool json = false;
};

const bool kRegistered =
    cli::register_command({"stats", "Topology report of a mesh (V, E, F, components, boundary loops, genus)",
                           [](CLI::App& app) -> cli::RunFn {
                             auto args = std::make_shared<StatsArgs>();
                             app.add_option("MESH", args->mesh, "input mesh (.ply, .obj, .off, .stl)")->required();
                             app.add_flag("--json", args->json, "print one JSON object instead of a table");
                             return [args] {
                               cli::print_report(mesh::topology_report(io::read_mesh(args->mesh)), args->json);
                               return 0;
                             };
                           }});

}  // namespace
}  // namespace holefill
