#include "merge_flags.h"

#include <fmt/format.h>

#include "cli.h"

namespace holefill::cli {

void MergeFlags::add_to(CLI::App& app) {
  app.add_flag("--no-align", no_align, "merge the scans at their poses as given, without refining them first");
  app.add_flag("--align", align,
               "refine the scans' poses against each other before merging (the default; as `holefill align` does)");
  app.add_option("--ramp", ramp,
                 "half-width of the SEEN band along each line of sight, a length "
                 "(converted to voxels, clamped to [3, 16])")
      ->capture_default_str();
  app.add_option("--ramp-voxels", ramp_voxels, "the half-width in voxels [1, 16], overriding --ramp");
  app.add_flag("--no-carve", no_carve, "no space carving: nothing becomes EMPTY");
  app.add_option("--carve-margin", carve_margin_voxels,
                 "carve only where a scan's surface extends this many voxels all round [0, 8]")
      ->capture_default_str();
  app.add_option("--deep-back", deep_back,
                 "drop scans' contributions deeper than this behind their surface where the scans of a surface facing "
                 "the other way saw free space: thin walls keep both faces (0 or off: VRIP's average)")
      ->capture_default_str();
}

void MergeFlags::apply(pipeline::ReconstructOptions& opts) const {
  // Every value given is checked, 0 included (it is not a way to say "unset").
  if (align && no_align) throw InputError("--align and --no-align: give one of them");
  opts.align = !no_align;
  if (ramp_voxels && !(*ramp_voxels >= 1 && *ramp_voxels <= 16))
    throw InputError(fmt::format("--ramp-voxels: {} not in [1, 16]", *ramp_voxels));
  if (!(carve_margin_voxels >= 0 && carve_margin_voxels <= 8))
    throw InputError(fmt::format("--carve-margin: {} not in [0, 8]", carve_margin_voxels));
  opts.ramp_m = parse_length_m(ramp, "--ramp");
  opts.ramp_voxels = ramp_voxels.value_or(0.0f);
  opts.carve = !no_carve;
  opts.carve_margin_voxels = carve_margin_voxels;
  const bool off = deep_back == "0" || deep_back == "0mm" || deep_back == "off";
  opts.deep_back_m = off ? 0.0 : parse_length_m(deep_back, "--deep-back");
}

}  // namespace holefill::cli
