// holefill render: a PNG picture of a mesh, boundary edges in red.
#include <charconv>
#include <cmath>
#include <memory>
#include <string>
#include <string_view>
#include <tuple>

#include "cli.h"
#include "io/io.h"
#include "render/render.h"

namespace holefill {
namespace {

struct RenderArgs {
  std::string mesh;
  std::string output;
  std::string view;
  std::string size;
  std::optional<std::string> caption;
  bool no_boundary = false;
};

const bool kRegistered = cli::register_command(
    {"render", "PNG picture of a mesh (boundary edges in red)", [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<RenderArgs>();
       app.add_option("MESH", args->mesh, "input mesh (.ply, .obj, .off, .stl)")->required();
       app.add_option("-o,--output", args->output, "output PNG")->required();
       app.add_option("--view", args->view,
                      "camera azimuth,elevation in degrees (default 30,20; elevation in [-90, 90])");
       app.add_option("--size", args->size, "image size WxH in pixels (default 800x800, each in [16, 8192])");
       app.add_option("--caption", args->caption,
                      "text in the top-left corner (default: file name and counts; \"\" for none)");
       app.add_flag("--no-boundary", args->no_boundary, "do not draw boundary edges");
       return [args] {
         render::RenderOptions opts;
         if (!args->view.empty()) {
           float az = 0, el = 0;
           if (!cli::parse_pair(args->view, ',', az, el) || !std::isfinite(az) || !std::isfinite(el) || el < -90.0f ||
               el > 90.0f)
             throw InputError("--view: '" + args->view +
                              "' is not azimuth,elevation in degrees with elevation in [-90, 90]");
           opts.azimuth_deg = az;
           opts.elevation_deg = el;
         }
         if (!args->size.empty()) std::tie(opts.width, opts.height) = cli::parse_image_size(args->size, "--size");
         opts.draw_boundary = !args->no_boundary;
         const Mesh mesh = io::read_mesh(args->mesh);
         opts.caption = args->caption ? *args->caption
                                      : std::filesystem::path(args->mesh).filename().string() + "  " +
                                            std::to_string(mesh.vertex_count()) + " vertices, " +
                                            std::to_string(mesh.face_count()) + " faces";
         render::write_png(render::render_mesh(mesh, opts), args->output);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
