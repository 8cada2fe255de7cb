// Image, write_png (decoded back with libpng) and draw_text.
#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <random>
#include <string>

#include "render/render.h"

namespace holefill::render {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("holefill_render_test_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Decodes a PNG file with libpng into RGB8; an empty image if it fails.
Image decode_png(const fs::path& path) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) return {};
  png.format = PNG_FORMAT_RGB;
  Image image(static_cast<int>(png.width), static_cast<int>(png.height));
  if (!png_image_finish_read(&png, nullptr, image.rgb.data(), 0, nullptr)) {
    png_image_free(&png);
    return {};
  }
  return image;
}

int count_not(const Image& image, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  int n = 0;
  for (std::size_t i = 0; i < image.rgb.size(); i += 3)
    if (image.rgb[i] != r || image.rgb[i + 1] != g || image.rgb[i + 2] != b) ++n;
  return n;
}

TEST(RenderImage, ConstructorFillsEveryPixel) {
  const Image image(7, 5, 10, 20, 30);
  ASSERT_EQ(image.rgb.size(), 7u * 5u * 3u);
  EXPECT_EQ(count_not(image, 10, 20, 30), 0);
}

TEST(RenderImage, NegativeSizeThrowsInputError) {
  EXPECT_THROW(Image(-1, 4), InputError);
  EXPECT_THROW(Image(4, 100000), InputError);
}

TEST(RenderImage, SetWritesOnePixelAndClipsOutside) {
  Image image(4, 3);
  image.set(2, 1, 1, 2, 3);
  image.set(-1, 0, 9, 9, 9);
  image.set(4, 0, 9, 9, 9);
  image.set(0, 3, 9, 9, 9);
  EXPECT_EQ(count_not(image, 0, 0, 0), 1);
  const std::size_t i = (1 * 4 + 2) * 3;
  EXPECT_EQ(image.rgb[i], 1);
  EXPECT_EQ(image.rgb[i + 1], 2);
  EXPECT_EQ(image.rgb[i + 2], 3);
}

TEST(RenderPng, RoundTripKeepsEveryByte) {
  TempDir dir;
  Image image(37, 23);
  std::mt19937 rng(12345);
  for (auto& byte : image.rgb) byte = static_cast<std::uint8_t>(rng() & 0xff);
  const fs::path path = dir.path() / "noise.png";
  write_png(image, path);
  const Image back = decode_png(path);
  ASSERT_EQ(back.width, 37);
  ASSERT_EQ(back.height, 23);
  EXPECT_EQ(back.rgb, image.rgb);
}

TEST(RenderPng, ReplacesAnExistingFileAndLeavesNoTemporary) {
  TempDir dir;
  const fs::path path = dir.path() / "out.png";
  write_png(Image(16, 16, 255, 0, 0), path);
  write_png(Image(20, 10, 0, 0, 255), path);
  const Image back = decode_png(path);
  ASSERT_EQ(back.width, 20);
  EXPECT_EQ(count_not(back, 0, 0, 255), 0);
  int files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1);
}

TEST(RenderPng, MissingFolderThrowsIoErrorNamingThePath) {
  TempDir dir;
  const fs::path path = dir.path() / "no_such_folder" / "out.png";
  try {
    write_png(Image(16, 16), path);
    FAIL() << "no exception";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("out.png"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path));
}

TEST(RenderPng, InconsistentImageThrowsInputError) {
  TempDir dir;
  Image image(8, 8);
  image.rgb.pop_back();
  EXPECT_THROW(write_png(image, dir.path() / "bad.png"), InputError);
  EXPECT_THROW(write_png(Image(), dir.path() / "empty.png"), InputError);
  EXPECT_FALSE(fs::exists(dir.path() / "bad.png"));
}

TEST(RenderText, DrawsPixelsInsideTheGlyphCell) {
  Image image(64, 32, 255, 255, 255);
  draw_text(image, 3, 4, "Hi", 0, 0, 0);
  const int drawn = count_not(image, 255, 255, 255);
  EXPECT_GT(drawn, 10);
  // Every drawn pixel lies inside the two glyph cells.
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const bool inside = x >= 3 && x < 3 + kGlyphAdvance + kGlyphWidth && y >= 4 && y < 4 + kGlyphHeight;
      if (!inside) {
        EXPECT_EQ(image.rgb[(y * image.width + x) * 3], 255) << x << "," << y;
      }
    }
}

TEST(RenderText, ScaleTwoDrawsFourTimesThePixels) {
  Image one(200, 60, 255, 255, 255);
  Image two(200, 60, 255, 255, 255);
  draw_text(one, 0, 0, "holefill 0.1", 0, 0, 0, 1);
  draw_text(two, 0, 0, "holefill 0.1", 0, 0, 0, 2);
  EXPECT_EQ(count_not(two, 255, 255, 255), 4 * count_not(one, 255, 255, 255));
}

TEST(RenderText, EveryPrintableCharacterButSpaceHasDots) {
  for (int c = 33; c <= 126; ++c) {
    Image image(8, 10, 255, 255, 255);
    draw_text(image, 1, 1, std::string(1, static_cast<char>(c)), 0, 0, 0);
    EXPECT_GT(count_not(image, 255, 255, 255), 0) << "character " << c;
  }
  Image image(8, 10, 255, 255, 255);
  draw_text(image, 1, 1, " ", 0, 0, 0);
  EXPECT_EQ(count_not(image, 255, 255, 255), 0);
}

TEST(RenderText, NewlineStartsALineBelow) {
  Image image(40, 40, 255, 255, 255);
  draw_text(image, 2, 2, "A\nB", 0, 0, 0);
  auto row_has_ink = [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < image.width; ++x)
        if (image.rgb[(y * image.width + x) * 3] != 255) return true;
    return false;
  };
  EXPECT_TRUE(row_has_ink(2, 2 + kGlyphHeight));
  EXPECT_TRUE(row_has_ink(2 + kLineAdvance, 2 + kLineAdvance + kGlyphHeight));
  // Both glyphs start at the left edge: nothing right of one glyph cell.
  for (int y = 0; y < image.height; ++y)
    for (int x = 2 + kGlyphWidth; x < image.width; ++x) EXPECT_EQ(image.rgb[(y * image.width + x) * 3], 255);
}

TEST(RenderText, ClipsAtTheBorderWithoutWritingOutside) {
  Image image(10, 10, 255, 255, 255);
  draw_text(image, -3, -4, "WW", 0, 0, 0, 3);
  draw_text(image, 8, 8, "long text that runs off the edge", 0, 0, 0, 2);
  draw_text(image, 2000000000, 5, "far away", 0, 0, 0, 64);
  EXPECT_EQ(image.rgb.size(), 300u);
  EXPECT_GT(count_not(image, 255, 255, 255), 0);
}

TEST(RenderText, BadScaleThrowsInputError) {
  Image image(10, 10);
  EXPECT_THROW(draw_text(image, 0, 0, "x", 0, 0, 0, 0), InputError);
  EXPECT_THROW(draw_text(image, 0, 0, "x", 0, 0, 0, 65), InputError);
}

}  // namespace
}  // namespace holefill::render
