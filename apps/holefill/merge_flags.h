#pragma once
// The merging flags that `merge`, `reconstruct` and `view` share, so that
// they take the same options with the same defaults (reconstruct's: the
// poses aligned, a 2 mm ramp and VRIP's conservative carving).
#include <CLI/CLI.hpp>

#include <optional>
#include <string>

#include "cli.h"
#include "pipeline/pipeline.h"

namespace holefill::cli {

struct MergeFlags {
  std::string ramp = length_text(pipeline::ReconstructOptions{}.ramp_m);            // --ramp, a length
  std::optional<float> ramp_voxels;                                                 // --ramp-voxels; none = from --ramp
  bool no_carve = false;                                                            // --no-carve
  float carve_margin_voxels = pipeline::ReconstructOptions{}.carve_margin_voxels;   // --carve-margin
  std::string deep_back = length_text(pipeline::ReconstructOptions{}.deep_back_m);  // --deep-back, a length
  bool no_align = false;                                                            // --no-align
  bool align = false;  // --align: the default, accepted so that older command lines still run

  // Adds --no-align, --align, --ramp, --ramp-voxels, --no-carve,
  // --carve-margin and --deep-back to `app`.
  void add_to(CLI::App& app);
  // Sets opts.align, ramp_m, ramp_voxels, carve, carve_margin_voxels and
  // deep_back_m; InputError naming the flag for a bad value.
  void apply(pipeline::ReconstructOptions& opts) const;
};

}  // namespace holefill::cli
