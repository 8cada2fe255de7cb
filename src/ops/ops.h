#pragma once
// holefill::ops: the thesis operators on the UNSEEN-EMPTY boundary
// (Firestone, sections 3.3-3.5) and the whole-model morphology of Nooruddin
// & Turk, each a double-buffered sweep that may be limited to a box.
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/core.h"
#include "volume/volume.h"

namespace holefill::ops {

enum class Operator {
  kErode,      // UNSEEN with an EMPTY 6-neighbour becomes EMPTY
  kDilate,     // EMPTY with an UNSEEN 6-neighbour becomes UNSEEN
  kExpand,     // normal-guided isosurface expansion (26-neighbourhood)
  kErodeAll,   // SEEN or UNSEEN with an EMPTY 6-neighbour becomes EMPTY
  kDilateAll,  // EMPTY with a SEEN or UNSEEN 6-neighbour becomes UNSEEN
};

// One step of a recipe: an operator and how many sweeps of it.
struct Step {
  Operator op = Operator::kErode;
  int sweeps = 1;  // >= 1
  friend bool operator==(const Step&, const Step&) = default;
};

// Parses "erode:2,dilate:2,expand:1" (names erode, dilate, expand,
// erode-all, dilate-all; ":N" optional, default 1); "" or "none" is the
// empty recipe. InputError naming the token otherwise.
std::vector<Step> parse_recipe(std::string_view text);
std::string format_recipe(std::span<const Step> steps);

struct SweepOptions {
  std::optional<Box> box;               // only voxels in the box may change; none = whole volume
  float expand_tolerance_deg = 22.5f;   // expand: max |angle - 90 deg|, in (0, 90]
  int threads = 0;                      // 0 = all cores; results do not depend on it
  ProgressFn progress;                  // optional, stage = operator name
};

// Applies the steps in order to `volume`, each sweep reading the volume as
// it was before the sweep. Voxels on the volume's outer one-voxel border
// never change. Returns the number of voxels changed in all.
std::int64_t apply_recipe(volume::Volume& volume, std::span<const Step> steps,
                          const SweepOptions& opts = {});

}  // namespace holefill::ops
