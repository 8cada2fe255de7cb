#pragma once
// holefill::render: pictures without a GPU or display. A software z-buffer
// renderer of triangle meshes (boundary edges in red, so holes show) and
// PNG output, also used for volume slices.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/core.h"

namespace holefill::render {

// The colours render_mesh paints with, so callers and tests can tell them
// apart: the background, the boundary edges, and the caption.
inline constexpr std::array<std::uint8_t, 3> kBackgroundRgb{255, 255, 255};
inline constexpr std::array<std::uint8_t, 3> kBoundaryRgb{220, 25, 25};
inline constexpr std::array<std::uint8_t, 3> kCaptionRgb{30, 30, 30};

// Metrics of draw_text's font, in font dots (times `scale` for pixels): each
// glyph is kGlyphWidth x kGlyphHeight (the last row holds descenders), the
// pen advances kGlyphAdvance per character and kLineAdvance per '\n'.
inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 8;
inline constexpr int kGlyphAdvance = 6;
inline constexpr int kLineAdvance = 10;

// An 8-bit RGB image, rows top to bottom, 3 bytes a pixel.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3

  Image() = default;
  // A w x h image filled with (r, g, b). Throws InputError unless
  // 0 <= w, h <= 65536.
  Image(int w, int h, std::uint8_t r = 0, std::uint8_t g = 0, std::uint8_t b = 0);
  // Sets pixel (x, y), x to the right, y down; pixels outside are ignored
  // (drawing clips at the border).
  void set(int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b);
};

// Writes the image as PNG (8-bit RGB, libpng), atomically: the file is
// encoded in memory, then written with write_file_atomically. Throws
// InputError for an image that is empty or whose rgb size is not
// width * height * 3, IoError when the file cannot be written.
void write_png(const Image& image, const std::filesystem::path& path);
// The same PNG in memory (for serving); InputError and IoError as above.
struct PngOptions {
  bool fast = false;  // libpng's PNG_IMAGE_FLAG_FAST: several times faster, files about a quarter larger
};
std::vector<std::uint8_t> encode_png(const Image& image, const PngOptions& opts = {});

// Draws text in a small built-in bitmap font (ASCII 32..126; other bytes
// draw as '?', '\n' starts a new line below x), top-left at (x, y) in pixels,
// scale = pixel size of one font dot. Clips at the image border. Throws
// InputError unless 1 <= scale <= 64.
void draw_text(Image& image, int x, int y, const std::string& text, std::uint8_t r, std::uint8_t g, std::uint8_t b,
               int scale = 1);

// A point to mark on a render: a ring in kMarkerRgb around its projection,
// drawn over the surface (visible even when behind it), and a label.
struct Marker {
  Vec3f position{};   // same frame as the mesh
  std::string label;  // drawn beside the ring; may be empty
};
inline constexpr std::array<std::uint8_t, 3> kMarkerRgb{200, 0, 200};

struct RenderOptions {
  int width = 800;                // pixels, [16, 8192]
  int height = 800;               // pixels, [16, 8192]
  float azimuth_deg = 30.0f;      // rotation about the vertical (y) axis
  float elevation_deg = 20.0f;    // camera height above the horizontal plane
  bool draw_boundary = true;      // boundary edges in red, a few pixels wide
  std::string caption;            // drawn in the top-left corner if not empty
  std::vector<Marker> markers{};  // rings drawn over the picture, e.g. handles
};

// Renders the mesh with flat shading (two-sided, a head light plus a key
// light) into an image, framing its bounding box; orthographic, y up. An
// empty mesh gives a plain background. Throws InputError on bad options.
//
// The camera looks at the centre of the bounding box of the vertices used
// by triangles; at azimuth 0 and elevation 0 it sits on +z looking along -z
// (x right, y up); a positive azimuth turns it towards +x, a positive
// elevation raises it above the object. The view is scaled and centred so
// that the screen-space bounding box of the projected vertices fills the
// image less a 5% margin on each side (and less the caption band at the
// top). Boundary edges (edges of exactly one triangle) are drawn in
// kBoundaryRgb, about 2.5 pixels wide, depth-tested against the surface with
// a small bias, so that holes on the visible side show and those behind the
// object do not. Outside faces are a light clay, inside (back) faces a cool
// grey. Images of up to 2048x2048 pixels are rendered at twice the size and
// averaged down (anti-aliasing); the caption is drawn afterwards, crisp, in
// kCaptionRgb. Options: width and height in [16, 8192], azimuth finite,
// elevation in [-90, 90]. Also throws InputError for a triangle with a
// vertex index out of range or a used vertex that is not finite, naming the
// triangle. Cost: about 0.15 s for 70k triangles at 800x800 (one core).
Image render_mesh(const Mesh& mesh, const RenderOptions& opts = {});

}  // namespace holefill::render
