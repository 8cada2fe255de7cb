// holefill compare: how far a mesh lies from a reference surface (a known
// true shape): the distance from each of its vertices to the reference's
// triangles, optionally only for the vertices in a cone of directions from
// the reference's centre (the cap a hole filler made, as `scan-sim
// --no-data-cap` names it).
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli.h"
#include "eval/eval.h"
#include "io/io.h"

namespace holefill {
namespace {

struct CompareArgs {
  std::string mesh, reference, cone;
  bool json = false;
};

const bool kRegistered = cli::register_command(
    {"compare", "Distances from a mesh's vertices to a reference surface (mean, p90, p99, max), optionally in a cone",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<CompareArgs>();
       app.add_option("MESH", args->mesh, "the mesh to measure (.ply, .obj, .off, .stl)")->required();
       app.add_option("REFERENCE", args->reference, "the true surface (.ply, .obj, .off, .stl)")->required();
       app.add_option("--cone", args->cone,
                      "x,y,z,deg: only vertices whose direction from the reference's box centre is within deg of "
                      "(x,y,z), as scan-sim --no-data-cap");
       app.add_flag("--json", args->json, "print one JSON object");
       return [args] {
         std::optional<cli::Cone> cone;
         if (!args->cone.empty()) cone = cli::parse_cone(args->cone, "--cone");
         const Mesh mesh = io::read_mesh(args->mesh);
         const Mesh reference = io::read_mesh(args->reference);
         if (reference.triangles.empty()) throw InputError("compare: '" + args->reference + "' has no faces");
         const auto [lo, hi] = bounding_box(reference.positions);
         const Vec3f centre = (lo + hi) * 0.5f;
         std::vector<Vec3f> points;
         for (const Vec3f& p : mesh.positions) {
           if (cone && dot(normalized(p - centre), normalized(cone->direction)) <
                           std::cos(cone->half_angle_deg * 3.14159265f / 180))
             continue;
           points.push_back(p);
         }
         // No cap on the search: every distance is the true one.
         const double diagonal = norm(hi - lo) + 1.0;
         const eval::PointToMesh d = eval::point_to_mesh(points, reference, diagonal);
         if (args->json) {
           const nlohmann::json j = {{"mesh", args->mesh}, {"reference", args->reference},
                                     {"cone", args->cone}, {"vertices", d.points},
                                     {"mean_m", d.mean_m}, {"p90_m", d.p90_m},
                                     {"p99_m", d.p99_m},   {"max_m", d.max_m}};
           std::cout << j.dump(2) << "\n";
           return 0;
         }
         std::cout << fmt::format(
             "{} vertices{}: distance to the reference mean {:.3f} mm, p90 {:.3f} mm, "
             "p99 {:.3f} mm, max {:.3f} mm\n",
             d.points, cone ? " in the cone" : "", d.mean_m * 1e3, d.p90_m * 1e3, d.p99_m * 1e3, d.max_m * 1e3);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
