// Image storage and PNG output.
#include <png.h>

#include <cstring>
#include <ostream>
#include <string>

#include "render/render.h"

namespace holefill::render {

namespace {
constexpr int kMaxImageSide = 65536;
}  // namespace

Image::Image(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  if (w < 0 || h < 0 || w > kMaxImageSide || h > kMaxImageSide)
    throw InputError("Image: size " + std::to_string(w) + "x" + std::to_string(h) + " not in [0, " +
                     std::to_string(kMaxImageSide) + "] per side");
  width = w;
  height = h;
  rgb.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3);
  for (std::size_t i = 0; i < rgb.size(); i += 3) {
    rgb[i] = r;
    rgb[i + 1] = g;
    rgb[i + 2] = b;
  }
}

void Image::set(int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + x) * 3;
  rgb[i] = r;
  rgb[i + 1] = g;
  rgb[i + 2] = b;
}

namespace {

std::vector<std::uint8_t> encode_png_named(const Image& image, const std::string& name, bool fast) {
  if (image.width <= 0 || image.height <= 0)
    throw InputError(name + ": cannot write an empty image (" + std::to_string(image.width) + "x" +
                     std::to_string(image.height) + ") as PNG");
  const std::size_t expected = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3;
  if (image.rgb.size() != expected)
    throw InputError(name + ": image rgb holds " + std::to_string(image.rgb.size()) +
                     " bytes, expected width * height * 3 = " + std::to_string(expected));

  // libpng's simplified API reports errors through its return value and
  // `message`, so there is no setjmp/longjmp to cross C++ frames.
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  if (fast) png.flags |= PNG_IMAGE_FLAG_FAST;
  const png_int_32 row_stride = image.width * 3;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, image.rgb.data(), row_stride, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    throw IoError(name + ": PNG encoding failed: " + message);
  }
  std::vector<std::uint8_t> encoded(size);
  if (!png_image_write_to_memory(&png, encoded.data(), &size, 0, image.rgb.data(), row_stride, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    throw IoError(name + ": PNG encoding failed: " + message);
  }
  encoded.resize(size);
  return encoded;
}

}  // namespace

std::vector<std::uint8_t> encode_png(const Image& image, const PngOptions& opts) {
  return encode_png_named(image, "PNG image", opts.fast);
}

void write_png(const Image& image, const std::filesystem::path& path) {
  const std::vector<std::uint8_t> encoded = encode_png_named(image, path.string(), false);
  write_file_atomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(encoded.data()), static_cast<std::streamsize>(encoded.size()));
  });
}

}  // namespace holefill::render
