// holefill slice: PNG pictures of volume slices (voxel states, normals,
// weights or signed distance), one slice or every slice of an axis.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <system_error>

#include <fmt/format.h>

#include "cli.h"
#include "render/render.h"
#include "slice/slice.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct SliceArgs {
  std::string volume;
  std::string axis = "z";
  std::optional<int> index;
  std::string view = "types";
  std::string output;
  std::string all_dir;
  std::optional<int> scale;  // none = the default
  bool no_legend = false;
  cli::MemoryLimit memory;  // --max-memory
};

const bool kRegistered = cli::register_command(
    {"slice", "PNG of a volume slice: voxel types, normals, weights or signed distance",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<SliceArgs>();
       app.add_option("VOL", args->volume, "input volume (.hfv, or VRIP's .vri)")->required();
       app.add_option("--axis", args->axis, "axis the slice is perpendicular to: x, y or z (default z)");
       auto* index = app.add_option("--index", args->index, "slice index along the axis");
       app.add_option("--view", args->view, "types (default), normals, weights or distance");
       auto* output = app.add_option("-o,--output", args->output, "output PNG (with --index)");
       auto* all =
           app.add_option("--all", args->all_dir, "write every slice of the axis to DIR/slice_<axis>_<index>.png");
       index->needs(output);
       output->needs(index);
       all->excludes(index)->excludes(output);
       app.add_option("--scale", args->scale, "pixels per voxel, [1, 64]; default: the longer side at least 512 px");
       app.add_flag("--no-legend", args->no_legend, "no legend strip below the picture");
       args->memory.add_to(app);
       return [args] {
         if (!args->index && args->all_dir.empty()) throw InputError("slice: give --index I -o PNG, or --all DIR");
         const slice::Axis axis = slice::parse_axis(args->axis, "--axis");
         const slice::SliceView view = slice::parse_view(args->view, "--view");
         // A value given is checked, 0 included (it is not a way to say "default").
         if (args->scale && (*args->scale < 1 || *args->scale > 64))
           throw InputError("--scale: " + std::to_string(*args->scale) + " not in [1, 64]");
         slice::SliceOptions opts;
         opts.scale = args->scale.value_or(0);
         opts.legend = !args->no_legend;
         const volume::Volume vol = volume::read_volume(args->volume);
         {
           // The picture slice_layout gives every slice of this axis, 4 bytes a
           // pixel, and its PNG.
           const slice::SliceLayout layout = slice::slice_layout(vol.dims(), axis, opts);
           const std::uint64_t width = std::uint64_t(layout.width_voxels) * layout.scale,
                               height = std::uint64_t(layout.height_voxels) * layout.scale + layout.legend_height_px;
           check_memory(2 * 4 * width * height, args->memory.bytes(), "slice",
                        fmt::format("pictures of {} x {} pixels", width, height));
         }
         if (args->index) {
           render::write_png(slice::render_slice(vol, axis, *args->index, view, opts), args->output);
           return 0;
         }
         const std::filesystem::path dir = args->all_dir;
         std::error_code ec;
         std::filesystem::create_directories(dir, ec);
         if (ec) throw IoError(dir.string() + ": cannot create directory: " + ec.message());
         // One weight scale for every slice, so the pictures compare.
         if (view == slice::SliceView::kWeights) opts.max_weight = slice::max_weight(vol);
         if (opts.max_weight == 0.0f && view == slice::SliceView::kWeights) opts.max_weight = 1.0f;
         const ProgressFn progress = cli::terminal_progress();
         const int count = slice::slice_count(vol.dims(), axis);
         for (int i = 0; i < count; ++i) {
           char name[64];
           std::snprintf(name, sizeof name, "slice_%c_%04d.png", slice::axis_name(axis), i);
           render::write_png(slice::render_slice(vol, axis, i, view, opts), dir / name);
           if (progress) progress("slice", double(i + 1) / count);
         }
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
