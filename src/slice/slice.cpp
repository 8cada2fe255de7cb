#include "slice/slice.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace holefill::slice {

namespace {

constexpr int kMaxScale = 64;

std::string range_text(int lo, int hi) { return "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]"; }

// A blue-cyan-green-yellow-red ramp: distinct from the white of SEEN in the
// types view and from the black and brown of the other states.
Rgb heat(float t) {
  static constexpr std::array<Rgb, 5> kStops{Rgb{0, 0, 255}, Rgb{0, 255, 255}, Rgb{0, 255, 0}, Rgb{255, 255, 0},
                                             Rgb{255, 0, 0}};
  t = std::clamp(t, 0.0f, 1.0f) * (kStops.size() - 1);
  const int i = std::min(static_cast<int>(t), static_cast<int>(kStops.size()) - 2);
  const float f = t - i;
  auto mix = [f](std::uint8_t a, std::uint8_t b) { return static_cast<std::uint8_t>(std::lround(a + (b - a) * f)); };
  return {mix(kStops[i].r, kStops[i + 1].r), mix(kStops[i].g, kStops[i + 1].g), mix(kStops[i].b, kStops[i + 1].b)};
}

std::uint8_t unit_to_byte(float c) {
  return static_cast<std::uint8_t>(std::lround(std::clamp((c + 1.0f) * 0.5f, 0.0f, 1.0f) * 255.0f));
}

void fill_rect(render::Image& image, int x0, int y0, int w, int h, Rgb c) {
  for (int y = std::max(0, y0); y < std::min(image.height, y0 + h); ++y)
    for (int x = std::max(0, x0); x < std::min(image.width, x0 + w); ++x) image.set(x, y, c.r, c.g, c.b);
}

// The legend's text scale: readable at the default 512 px and still fitting
// a small picture.
int text_scale(int width_px) { return width_px >= 400 ? 2 : 1; }

void draw_legend(render::Image& image, const SliceLayout& layout, Axis axis, int index, SliceView view, float max_w) {
  const int s = text_scale(image.width);
  const int y0 = layout.height_voxels * layout.scale;
  const int pad = 2 * s;
  const int ty = y0 + pad;
  const int box = (render::kGlyphHeight - 1) * s;
  fill_rect(image, 0, y0, image.width, layout.legend_height_px, Rgb{48, 48, 48});
  const std::string where = std::string(1, axis_name(axis)) + "=" + std::to_string(index);
  int x = pad;
  auto label = [&](const std::string& text) {
    render::draw_text(image, x, ty, text, 230, 230, 230, s);
    x += (static_cast<int>(text.size()) + 1) * render::kGlyphAdvance * s;
  };
  label(where);
  switch (view) {
    case SliceView::kTypes:
      for (const auto& [c, name] :
           {std::pair{kEmptyColour, "EMPTY"}, std::pair{kUnseenColour, "UNSEEN"}, std::pair{kSeenColour, "SEEN"}}) {
        // A light frame so that the black EMPTY swatch shows on the dark strip.
        fill_rect(image, x - 1, ty - 1, box + 2, box + 2, Rgb{160, 160, 160});
        fill_rect(image, x, ty, box, box, c);
        x += box + 2 * s;
        label(name);
      }
      break;
    case SliceView::kNormals: label("normal (n+1)/2"); break;
    case SliceView::kWeights: {
      label("weight 0");
      const int bar = 64 * s;
      for (int i = 0; i < bar; ++i) fill_rect(image, x + i, ty, 1, box, heat(i / float(bar - 1)));
      x += bar + 4 * s;
      char text[32];
      std::snprintf(text, sizeof text, "%.3g", max_w);
      label(text);
      break;
    }
    case SliceView::kDistance: {
      char text[32];
      std::snprintf(text, sizeof text, "-%.3g", kDefaultMaxDistanceVoxels);
      label(text);
      const int bar = 64 * s;
      for (int i = 0; i < bar; ++i)
        fill_rect(
            image, x + i, ty, 1, box,
            distance_colour((2.0f * i / float(bar - 1) - 1.0f) * kDefaultMaxDistanceVoxels, kDefaultMaxDistanceVoxels));
      x += bar + 4 * s;
      std::snprintf(text, sizeof text, "+%.3g voxels", kDefaultMaxDistanceVoxels);
      label(text);
      break;
    }
  }
}

}  // namespace

Axis parse_axis(std::string_view text, std::string_view option) {
  if (text == "x") return Axis::kX;
  if (text == "y") return Axis::kY;
  if (text == "z") return Axis::kZ;
  throw InputError(std::string(option) + ": '" + std::string(text) + "' is not one of x, y, z");
}

SliceView parse_view(std::string_view text, std::string_view option) {
  if (text == "types") return SliceView::kTypes;
  if (text == "normals") return SliceView::kNormals;
  if (text == "weights") return SliceView::kWeights;
  if (text == "distance") return SliceView::kDistance;
  throw InputError(std::string(option) + ": '" + std::string(text) +
                   "' is not one of types, normals, weights, distance");
}

char axis_name(Axis axis) { return axis == Axis::kX ? 'x' : (axis == Axis::kY ? 'y' : 'z'); }

std::string_view view_name(SliceView view) {
  switch (view) {
    case SliceView::kTypes: return "types";
    case SliceView::kNormals: return "normals";
    case SliceView::kWeights: return "weights";
    case SliceView::kDistance: return "distance";
  }
  return "types";
}

int slice_count(Dims dims, Axis axis) { return axis == Axis::kX ? dims.x : (axis == Axis::kY ? dims.y : dims.z); }

SliceLayout slice_layout(Dims dims, Axis axis, const SliceOptions& opts) {
  if (opts.scale < 0 || opts.scale > kMaxScale)
    throw InputError("slice: scale " + std::to_string(opts.scale) + " not in " + range_text(0, kMaxScale));
  if (opts.min_long_side_px <= 0)
    throw InputError("slice: min_long_side_px " + std::to_string(opts.min_long_side_px) + " is not positive");
  SliceLayout layout;
  layout.width_voxels = axis == Axis::kX ? dims.y : dims.x;
  layout.height_voxels = axis == Axis::kZ ? dims.y : dims.z;
  const int longer = std::max(1, std::max(layout.width_voxels, layout.height_voxels));
  layout.scale = opts.scale > 0 ? opts.scale : std::clamp((opts.min_long_side_px + longer - 1) / longer, 1, kMaxScale);
  if (opts.legend)
    layout.legend_height_px = (render::kGlyphHeight + 4) * text_scale(layout.width_voxels * layout.scale);
  return layout;
}

Rgb voxel_colour(const volume::Element& element, SliceView view, float max_w) {
  switch (element.state) {
    case volume::State::kEmpty: return kEmptyColour;
    case volume::State::kUnseen: return kUnseenColour;
    case volume::State::kSeen: break;
  }
  switch (view) {
    case SliceView::kTypes: return kSeenColour;
    case SliceView::kNormals: {
      if (!element.has_normal()) return kNoNormalColour;
      const Vec3f n = normalized(element.normal());
      return {unit_to_byte(n.x), unit_to_byte(n.y), unit_to_byte(n.z)};
    }
    case SliceView::kWeights: return heat(max_w > 0 ? element.weight() / max_w : 0.0f);
    case SliceView::kDistance: return distance_colour(element.distance_voxels(), kDefaultMaxDistanceVoxels);
  }
  return kSeenColour;
}

Rgb distance_colour(float distance_voxels, float max_distance_voxels) {
  const float t = max_distance_voxels > 0 ? std::clamp(distance_voxels / max_distance_voxels, -1.0f, 1.0f) : 0.0f;
  // Diverging: blue inside, white on the surface, red outside.
  auto mix = [](float a, float b, float f) { return static_cast<std::uint8_t>(std::lround(a + (b - a) * f)); };
  if (t < 0) return {mix(255, 30, -t), mix(255, 60, -t), 255};
  return {255, mix(255, 40, t), mix(255, 30, t)};
}

render::Image render_slice(const volume::Volume& volume, Axis axis, int index, SliceView view,
                           const SliceOptions& opts) {
  const Dims dims = volume.dims();
  const int count = slice_count(dims, axis);
  if (index < 0 || index >= count)
    throw InputError(std::string("slice: index ") + std::to_string(index) + " on axis " + axis_name(axis) + " not in " +
                     range_text(0, count - 1));
  if (!(opts.max_weight >= 0.0f) || !std::isfinite(opts.max_weight))
    throw InputError("slice: max_weight " + std::to_string(opts.max_weight) + " is not >= 0");
  const SliceLayout layout = slice_layout(dims, axis, opts);

  // Gather the slice's elements, u fastest, from whole scanlines.
  std::vector<volume::Element> cells(static_cast<std::size_t>(layout.width_voxels) * layout.height_voxels);
  std::vector<volume::Element> line(static_cast<std::size_t>(dims.x));
  auto cell = [&](int u, int v) -> volume::Element& {
    return cells[static_cast<std::size_t>(v) * layout.width_voxels + u];
  };
  if (axis == Axis::kX) {
    // One voxel of every line: walking its run headers is O(runs), where a
    // full decode would be O(dims.x) (the dragon at 0.35 mm: 30x faster).
    for (int z = 0; z < dims.z; ++z)
      for (int y = 0; y < dims.y; ++y) cell(y, z) = volume.encoded_line(y, z).at(index);
  } else {
    for (int v = 0; v < layout.height_voxels; ++v) {
      volume.read_line(axis == Axis::kZ ? v : index, axis == Axis::kZ ? index : v, line);
      std::copy(line.begin(), line.end(), cells.begin() + static_cast<std::ptrdiff_t>(v) * layout.width_voxels);
    }
  }

  float max_w = opts.max_weight;
  if (max_w == 0.0f)
    for (const auto& e : cells)
      if (e.state == volume::State::kSeen) max_w = std::max(max_w, e.weight());

  const int s = layout.scale;
  render::Image image(layout.width_voxels * s, layout.height_voxels * s + layout.legend_height_px);
  for (int v = 0; v < layout.height_voxels; ++v)
    for (int u = 0; u < layout.width_voxels; ++u)
      fill_rect(image, u * s, (layout.height_voxels - 1 - v) * s, s, s, voxel_colour(cell(u, v), view, max_w));
  if (opts.legend) draw_legend(image, layout, axis, index, view, max_w);
  return image;
}

float max_weight(const volume::Volume& volume) {
  const Dims dims = volume.dims();
  std::vector<volume::Element> line(static_cast<std::size_t>(dims.x));
  float max_w = 0.0f;
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y) {
      volume::Element constant;
      if (volume.line_is_constant(y, z, &constant)) {
        if (constant.state == volume::State::kSeen) max_w = std::max(max_w, constant.weight());
        continue;
      }
      volume.read_line(y, z, line);
      for (const auto& e : line)
        if (e.state == volume::State::kSeen) max_w = std::max(max_w, e.weight());
    }
  return max_w;
}

}  // namespace holefill::slice
