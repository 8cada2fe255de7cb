#pragma once
// holefill::render: pictures without a GPU or display. A software z-buffer
// renderer of triangle meshes (boundary edges in red, so holes show) and
// PNG output, also used for volume slices.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/core.h"

namespace holefill::render {

// An 8-bit RGB image, rows top to bottom, 3 bytes a pixel.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3

  Image() = default;
  Image(int w, int h, std::uint8_t r = 0, std::uint8_t g = 0, std::uint8_t b = 0);
  void set(int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b);
};

// Writes the image as PNG, atomically (IoError on failure).
void write_png(const Image& image, const std::filesystem::path& path);

// Draws text in a small built-in bitmap font (ASCII 32..126), top-left at
// (x, y) in pixels, scale = pixel size of one font dot.
void draw_text(Image& image, int x, int y, const std::string& text,
               std::uint8_t r, std::uint8_t g, std::uint8_t b, int scale = 1);

struct RenderOptions {
  int width = 800;               // pixels, [16, 8192]
  int height = 800;              // pixels, [16, 8192]
  float azimuth_deg = 30.0f;     // rotation about the vertical (y) axis
  float elevation_deg = 20.0f;   // camera height above the horizontal plane
  bool draw_boundary = true;     // boundary edges in red, a few pixels wide
  std::string caption;           // drawn in the top-left corner if not empty
};

// Renders the mesh with flat shading (two-sided, a head light plus a key
// light) into an image, framing its bounding box; orthographic, y up. An
// empty mesh gives a plain background. Throws InputError on bad options.
Image render_mesh(const Mesh& mesh, const RenderOptions& opts = {});

}  // namespace holefill::render
