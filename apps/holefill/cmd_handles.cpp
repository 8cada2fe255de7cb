// holefill handles: where the handles of a volume (or a closed mesh) are,
// how big, which repair is cheaper and what evidence it would overrule.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "cli.h"
#include "extract/extract.h"
#include "fill/fill.h"
#include "handles/handles.h"
#include "handles_report.h"
#include "io/io.h"
#include "mesh/mesh.h"
#include "pipeline/pipeline.h"
#include "render/render.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct HandlesArgs {
  std::string input;
  bool filled = false;
  std::string voxel = "0.5mm";
  std::optional<int> radius;  // none = as reconstruct's handle stage searches a volume, 8 for a mesh
  std::string picture;
  bool json = false;
  cli::MemoryLimit memory;  // --max-memory
};

bool is_mesh_path(const std::filesystem::path& p) { return io::mesh_format_of(p).has_value(); }

// The memory estimate of `handles MESH`, before the mesh is voxelised: the
// voxelisation, the all-UNSEEN evidence volume beside it (a line index) and
// the handle search on the solid (pipeline::estimate_memory_bytes: about a
// byte a voxel of the grid).
void check_mesh_memory(const Mesh& mesh, double voxel_size_m, std::uint64_t limit) {
  const handles::MeshSolidGrid grid = handles::solid_grid_of_mesh(mesh, voxel_size_m);
  const Dims d = grid.dims;
  const auto lines = static_cast<std::uint64_t>(d.y) * static_cast<std::uint64_t>(d.z);
  const std::uint64_t bytes = handles::estimate_solid_of_mesh_bytes(mesh, voxel_size_m) +
                              lines * sizeof(volume::EncodedLine) + pipeline::estimate_memory_bytes(d, 0);
  check_memory(bytes, limit, "handles",
               fmt::format("a {} x {} x {} grid for the mesh at --voxel {:g} mm", d.x, d.y, d.z, voxel_size_m * 1000));
}

const bool kRegistered = cli::register_command(
    {"handles", "Every handle of a volume or closed mesh: position, tunnel and handle loops, cheaper repair, evidence",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<HandlesArgs>();
       app.add_option(
              "INPUT", args->input,
              "a merged volume (.hfv; the default cut fill runs first), or a closed mesh (.ply, .obj, .off, .stl)")
           ->required();
       app.add_flag("--filled", args->filled,
                    "the volume is already filled: no cut, EMPTY counts as carved (implied, with the file's own "
                    "evidence, for a volume that reconstruct --keep-volume wrote)");
       app.add_option("--voxel", args->voxel, "voxel size for a mesh input")->capture_default_str();
       app.add_option("--radius", args->radius,
                      "search radius, voxels [1, 64]: tunnels and tubes up to ~2x as wide are located (default: for a "
                      "volume the radius of reconstruct's handle stage at its voxel and the default --handle-loop, "
                      "so that the same handles are found; 8 for a mesh)");
       app.add_option("--picture", args->picture, "render the mesh with each handle marked to this PNG");
       app.add_flag("--json", args->json, "print one JSON object instead of the table");
       args->memory.add_to(app);
       return [args] {
         if (args->radius && (*args->radius < 1 || *args->radius > 64))
           throw InputError(fmt::format("--radius: {} not in [1, 64]", *args->radius));
         if (!args->picture.empty()) cli::check_output_path(args->picture, "--picture", {".png"}, false);
         const ProgressFn progress = cli::terminal_progress();
         std::optional<volume::Volume> filled, before;
         if (is_mesh_path(args->input)) {
           const double voxel_m = cli::parse_length_m(args->voxel, "--voxel");
           const Mesh mesh = io::read_mesh(args->input);
           // Inside and outside are the parity of crossings: an open mesh
           // has neither, and its solid is noise that takes minutes to search.
           const mesh::TopologyReport topology = mesh::topology_report(mesh);
           if (topology.boundary_edges > 0)
             throw InputError(
                 fmt::format("{}: the mesh is open ({} boundary loop(s), {} boundary edges); handles "
                             "needs a closed mesh (close it first, e.g. with fill-fan)",
                             args->input, topology.boundary_loops, topology.boundary_edges));
           try {
             check_mesh_memory(mesh, voxel_m, args->memory.bytes());
             filled.emplace(handles::solid_of_mesh(mesh, voxel_m));
           } catch (const InputError& e) {
             throw InputError(fmt::format("{}: {}", args->input, e.what()));
           }
           before.emplace(handles::evidence_free_like(*filled));
         } else {
           filled.emplace(volume::read_volume(args->input));
           // A volume that records what was UNSEEN before its fill (reconstruct
           // --keep-volume) is filled, and that mask is its evidence.
           const std::optional<volume::Volume>& before_fill = filled->evidence().unseen_before_fill;
           if (before_fill) {
             before.emplace(*before_fill);
           } else if (!args->filled) {
             cli::check_fill_memory(*filled, args->memory, "handles");
             before.emplace(handles::unseen_mask(*filled));
             fill::fill_mincut(*filled, {.progress = progress});
           }
         }
         cli::check_fill_memory(*filled, args->memory, "handles");
         // The merge's weak evidence, as the file keeps it: without it every
         // carved voxel counts as strong evidence.
         const std::optional<volume::Volume>& weak = filled->evidence().weak;
         const handles::HandleReport report = handles::find_handles(
             *filled, before ? &*before : nullptr,
             {.radius_voxels =
                  args->radius ? *args->radius
                  : is_mesh_path(args->input)
                      ? 8
                      : handles::search_radius_for(handles::HandleRemovalOptions{}.max_loop_m, filled->voxel_size_m()),
              .removal_rule = handles::evidence_rule_for(*filled),
              .weak_evidence = weak ? &*weak : nullptr,
              .progress = progress});
         if (!args->picture.empty()) {
           const Mesh mesh = extract::extract_mesh(*filled, {.fill = extract::Fill::kVrip});
           render::RenderOptions ro;
           ro.caption =
               fmt::format("{}: genus {}, {} handle(s) located", std::filesystem::path(args->input).filename().string(),
                           report.before.genus, report.handles.size());
           for (std::size_t k = 0; k < report.handles.size(); ++k)
             ro.markers.push_back({report.handles[k].position_m, std::to_string(k + 1)});
           render::write_png(render::render_mesh(mesh, ro), args->picture);
         }
         if (args->json)
           std::cout << cli::handle_report_json(report).dump(2) << "\n";
         else
           std::cout << cli::handle_report_table(report);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
