#pragma once
// holefill::slice: pictures of one slice of a volume, for looking at the
// three voxel states, the normals and the weights (the viewer's and
// `holefill slice`'s images).
//
// Layout: a slice perpendicular to `axis` at voxel `index` shows the two
// other axes, the first one (u) to the right and the second one (v) up:
//   axis x: u = y, v = z;   axis y: u = x, v = z;   axis z: u = x, v = y.
// Voxel (u, v) covers the square of pixels
//   x in [u * scale, (u + 1) * scale), y in [(V - 1 - v) * scale, (V - v) * scale)
// (V = voxels along v; image rows run top to bottom), scaled up by an integer
// factor by nearest neighbour. Below the picture, a strip of
// legend_height_px pixels holds the legend (drawn with render::draw_text).
#include <cstdint>
#include <string_view>

#include "core/core.h"
#include "render/render.h"
#include "volume/volume.h"

namespace holefill::slice {

enum class Axis { kX, kY, kZ };

enum class SliceView {
  kTypes,     // EMPTY black, UNSEEN brown, SEEN white
  kNormals,   // SEEN: normal as colour (n + 1) / 2 (grey without a normal); others as kTypes
  kWeights,   // SEEN: heat map of the weight, blue (0) .. red (max_weight); others as kTypes
  kDistance,  // SEEN: signed distance, blue (inside) .. white (0) .. red (outside), see distance_colour; others as
              // kTypes
};

// Parse "x", "y", "z" and "types", "normals", "weights", "distance"; InputError naming
// `option` otherwise.
Axis parse_axis(std::string_view text, std::string_view option = "--axis");
SliceView parse_view(std::string_view text, std::string_view option = "--view");
char axis_name(Axis axis);
std::string_view view_name(SliceView view);

// The colours of the views, 8-bit RGB.
struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend constexpr bool operator==(Rgb, Rgb) = default;
};
inline constexpr Rgb kEmptyColour{0, 0, 0};
inline constexpr Rgb kUnseenColour{140, 85, 35};
inline constexpr Rgb kSeenColour{255, 255, 255};
inline constexpr Rgb kNoNormalColour{128, 128, 128};

struct SliceOptions {
  int scale = 0;  // pixels per voxel, [1, 64]; 0 = the smallest factor that makes the longer side >= min_long_side_px
                  // (at most 64)
  int min_long_side_px = 512;  // for scale = 0, > 0
  float max_weight = 0.0f;     // weights view: weight shown red, > 0; 0 = the largest weight in the slice
  bool legend = true;          // draw the legend strip
};

// Where the picture lies in the image (see Layout above).
struct SliceLayout {
  int width_voxels = 0;      // voxels along u
  int height_voxels = 0;     // voxels along v
  int scale = 1;             // pixels per voxel
  int legend_height_px = 0;  // strip below the picture; 0 without legend
};
SliceLayout slice_layout(Dims dims, Axis axis, const SliceOptions& opts = {});

// The number of slices along `axis` (dims along it).
int slice_count(Dims dims, Axis axis);

// The distance view's ramp: -max .. 0 .. +max voxels as blue .. white ..
// red, clamped beyond; kDistance uses kDefaultMaxDistanceVoxels.
inline constexpr float kDefaultMaxDistanceVoxels = 4.0f;
Rgb distance_colour(float distance_voxels, float max_distance_voxels);

// The colour of one voxel in a view, with the weights view scaled to
// max_weight (> 0).
Rgb voxel_colour(const volume::Element& element, SliceView view, float max_weight);

// Renders slice `index` (0 <= index < slice_count) of the volume, reading
// the needed scanlines with Volume::read_line. Throws InputError naming
// the axis and the valid range if index is out of range, or if the options
// are out of range.
render::Image render_slice(const volume::Volume& volume, Axis axis, int index, SliceView view,
                           const SliceOptions& opts = {});

// The largest weight of any SEEN voxel in the volume (0 if none), e.g. for
// one max_weight across all slices.
float max_weight(const volume::Volume& volume);

}  // namespace holefill::slice
