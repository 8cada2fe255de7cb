#include "slice/slice.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace holefill::slice {
namespace {

using volume::Element;

Rgb pixel(const render::Image& im, int x, int y) {
  const std::size_t i = (std::size_t(y) * im.width + x) * 3;
  return {im.rgb[i], im.rgb[i + 1], im.rgb[i + 2]};
}

void set_voxel(volume::Volume& vol, int x, int y, int z, const Element& e) {
  std::vector<Element> line(static_cast<std::size_t>(vol.dims().x));
  vol.read_line(y, z, line);
  line[x] = e;
  vol.write_line(y, z, line);
}

// 6 x 5 x 4 voxels, EMPTY, with one UNSEEN and two SEEN voxels.
volume::Volume small_volume() {
  volume::Volume vol({6, 5, 4}, 0.01, {0, 0, 0}, Element::empty());
  set_voxel(vol, 1, 2, 3, Element::unseen());
  set_voxel(vol, 4, 0, 3, Element::seen(0.5f, 2.0f, {1, 0, 0}));
  set_voxel(vol, 5, 4, 1, Element::seen(-0.5f, 8.0f, {0, 0, -1}));
  return vol;
}

// The centre pixel of voxel (u, v) (see the layout in slice.h).
Rgb voxel_pixel(const render::Image& im, const SliceLayout& l, int u, int v) {
  return pixel(im, u * l.scale + l.scale / 2, (l.height_voxels - 1 - v) * l.scale + l.scale / 2);
}

constexpr SliceOptions kPlain{.scale = 3, .legend = false};

TEST(SliceLayout, AutoScaleMakesTheLongerSideAtLeast512) {
  const SliceLayout l = slice_layout({40, 30, 4}, Axis::kZ);
  EXPECT_EQ(l.width_voxels, 40);
  EXPECT_EQ(l.height_voxels, 30);
  EXPECT_EQ(l.scale, 13);                                  // 40 * 13 = 520 >= 512 > 40 * 12
  EXPECT_EQ(slice_layout({6, 5, 4}, Axis::kZ).scale, 64);  // the largest factor
  EXPECT_EQ(slice_layout({600, 5, 4}, Axis::kZ).scale, 1);
}

TEST(RenderSlice, TypesViewColoursKnownVoxels) {
  const volume::Volume vol = small_volume();
  const render::Image im = render_slice(vol, Axis::kZ, 3, SliceView::kTypes, kPlain);
  const SliceLayout l = slice_layout(vol.dims(), Axis::kZ, kPlain);
  ASSERT_EQ(im.width, 18);
  ASSERT_EQ(im.height, 15);
  EXPECT_EQ(voxel_pixel(im, l, 1, 2), kUnseenColour);
  EXPECT_EQ(voxel_pixel(im, l, 4, 0), kSeenColour);
  EXPECT_EQ(voxel_pixel(im, l, 0, 0), kEmptyColour);
  // Voxel (4, 0) is the bottom row: y pixels 12..14, x 12..14.
  EXPECT_EQ(pixel(im, 12, 12), kSeenColour);
  EXPECT_EQ(pixel(im, 14, 14), kSeenColour);
  EXPECT_EQ(pixel(im, 11, 14), kEmptyColour);
}

TEST(RenderSlice, AxisXShowsYRightAndZUp) {
  const volume::Volume vol = small_volume();
  const render::Image im = render_slice(vol, Axis::kX, 1, SliceView::kTypes, kPlain);
  const SliceLayout l = slice_layout(vol.dims(), Axis::kX, kPlain);
  EXPECT_EQ(im.width, 5 * 3);
  EXPECT_EQ(im.height, 4 * 3);
  EXPECT_EQ(voxel_pixel(im, l, 2, 3), kUnseenColour);  // (y, z) = (2, 3)
  EXPECT_EQ(voxel_pixel(im, l, 3, 2), kEmptyColour);
}

TEST(RenderSlice, AxisYShowsXRightAndZUp) {
  const volume::Volume vol = small_volume();
  const render::Image im = render_slice(vol, Axis::kY, 4, SliceView::kTypes, kPlain);
  const SliceLayout l = slice_layout(vol.dims(), Axis::kY, kPlain);
  EXPECT_EQ(voxel_pixel(im, l, 5, 1), kSeenColour);  // (x, z) = (5, 1)
  EXPECT_EQ(voxel_pixel(im, l, 1, 5 - 4), kEmptyColour);
}

TEST(RenderSlice, NormalsViewShowsNormalAsColour) {
  const volume::Volume vol = small_volume();
  const render::Image im = render_slice(vol, Axis::kZ, 1, SliceView::kNormals, kPlain);
  const SliceLayout l = slice_layout(vol.dims(), Axis::kZ, kPlain);
  EXPECT_EQ(voxel_pixel(im, l, 5, 4), (Rgb{128, 128, 0}));  // (0, 0, -1) -> (0.5, 0.5, 0)
  const render::Image top = render_slice(vol, Axis::kZ, 3, SliceView::kNormals, kPlain);
  EXPECT_EQ(voxel_pixel(top, l, 4, 0), (Rgb{255, 128, 128}));  // (1, 0, 0)
  EXPECT_EQ(voxel_pixel(top, l, 1, 2), kUnseenColour);
}

TEST(RenderSlice, WeightsViewMapsMaxWeightToRedAndZeroToBlue) {
  const volume::Volume vol = small_volume();
  SliceOptions o = kPlain;
  o.max_weight = 8.0f;
  const SliceLayout l = slice_layout(vol.dims(), Axis::kZ, o);
  EXPECT_EQ(voxel_pixel(render_slice(vol, Axis::kZ, 1, SliceView::kWeights, o), l, 5, 4), (Rgb{255, 0, 0}));
  // Weight 2 of 8: a quarter of the ramp, cyan.
  EXPECT_EQ(voxel_pixel(render_slice(vol, Axis::kZ, 3, SliceView::kWeights, o), l, 4, 0), (Rgb{0, 255, 255}));
  EXPECT_FLOAT_EQ(max_weight(vol), 8.0f);
}

TEST(RenderSlice, LegendAddsAStripBelowThePicture) {
  const volume::Volume vol = small_volume();
  SliceOptions o = kPlain;
  o.legend = true;
  const render::Image im = render_slice(vol, Axis::kZ, 3, SliceView::kTypes, o);
  const SliceLayout l = slice_layout(vol.dims(), Axis::kZ, o);
  EXPECT_GT(l.legend_height_px, 0);
  EXPECT_EQ(im.height, 15 + l.legend_height_px);
  EXPECT_EQ(voxel_pixel(im, l, 1, 2), kUnseenColour);
}

TEST(RenderSlice, IndexOutOfRangeThrowsInputErrorNamingTheRange) {
  const volume::Volume vol = small_volume();
  EXPECT_THROW(render_slice(vol, Axis::kZ, -1, SliceView::kTypes), InputError);
  EXPECT_THROW(render_slice(vol, Axis::kX, 6, SliceView::kTypes), InputError);
  try {
    render_slice(vol, Axis::kZ, 4, SliceView::kTypes);
    FAIL();
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("axis z"), std::string::npos) << what;
    EXPECT_NE(what.find("[0, 3]"), std::string::npos) << what;
  }
}

TEST(SliceParse, AxisAndViewNames) {
  EXPECT_EQ(parse_axis("y"), Axis::kY);
  EXPECT_EQ(parse_view("weights"), SliceView::kWeights);
  EXPECT_THROW(parse_axis("w"), InputError);
  EXPECT_THROW(parse_view("colour"), InputError);
}

}  // namespace
}  // namespace holefill::slice
