// render_mesh on tiny hand-made meshes with known pictures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "render/render.h"

namespace holefill::render {
namespace {

struct Rgb {
  int r, g, b;
};

Rgb pixel(const Image& image, int x, int y) {
  const std::size_t i = (static_cast<std::size_t>(y) * image.width + x) * 3;
  return {image.rgb[i], image.rgb[i + 1], image.rgb[i + 2]};
}

bool is_background(Rgb p) { return p.r == kBackgroundRgb[0] && p.g == kBackgroundRgb[1] && p.b == kBackgroundRgb[2]; }

// Strongly red: only boundary lines (and their blend with white) look so.
bool is_red(Rgb p) { return p.r > 180 && p.g < 90 && p.b < 90; }

int count_if(const Image& image, bool (*pred)(Rgb)) {
  int n = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) n += pred(pixel(image, x, y)) ? 1 : 0;
  return n;
}

int count_covered(const Image& image) { return image.width * image.height - count_if(image, is_background); }

// An axis-aligned square of side `size` centred at `c`, in the plane normal
// to `axis` (0 x, 1 y, 2 z), counter-clockwise seen from +axis unless `flip`.
Mesh square(Vec3f c, float size, int axis = 2, bool flip = false) {
  const int u = (axis + 1) % 3;
  const int v = (axis + 2) % 3;
  Mesh m;
  for (const auto& [a, b] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
    Vec3f p = c;
    p[u] += 0.5f * size * a;
    p[v] += 0.5f * size * b;
    m.positions.push_back(p);
  }
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  if (flip)
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

// A closed cube [lo, hi]^3 (12 triangles, outward), optionally without its
// +z face (then open, with a square boundary loop).
Mesh cube(Vec3f lo, Vec3f hi, bool open_top_z = false) {
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.push_back({(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z});
  const std::array<std::array<std::uint32_t, 4>, 6> quads = {{
      {0, 2, 3, 1},  // -z
      {4, 5, 7, 6},  // +z
      {0, 1, 5, 4},  // -y
      {2, 6, 7, 3},  // +y
      {0, 4, 6, 2},  // -x
      {1, 3, 7, 5},  // +x
  }};
  for (std::size_t q = 0; q < quads.size(); ++q) {
    if (open_top_z && q == 1) continue;
    const auto& f = quads[q];
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

Mesh concat(const Mesh& a, const Mesh& b) {
  Mesh m = a;
  const auto offset = static_cast<std::uint32_t>(a.positions.size());
  m.positions.insert(m.positions.end(), b.positions.begin(), b.positions.end());
  for (auto t : b.triangles) m.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  return m;
}

RenderOptions front_view(int size = 64) {
  RenderOptions o;
  o.width = size;
  o.height = size;
  o.azimuth_deg = 0;
  o.elevation_deg = 0;
  return o;
}

TEST(RenderMesh, OutputHasTheRequestedSize) {
  RenderOptions o = front_view();
  o.width = 123;
  o.height = 77;
  const Image image = render_mesh(square({0, 0, 0}, 1), o);
  EXPECT_EQ(image.width, 123);
  EXPECT_EQ(image.height, 77);
  EXPECT_EQ(image.rgb.size(), 123u * 77u * 3u);
}

TEST(RenderMesh, SquareFacingTheCameraCoversTheCentreNotTheCorners) {
  RenderOptions o = front_view();
  o.draw_boundary = false;
  const Image image = render_mesh(square({0, 0, 0}, 2), o);
  EXPECT_FALSE(is_background(pixel(image, 32, 32)));
  EXPECT_TRUE(is_background(pixel(image, 0, 0)));
  EXPECT_TRUE(is_background(pixel(image, 63, 0)));
  EXPECT_TRUE(is_background(pixel(image, 0, 63)));
  EXPECT_TRUE(is_background(pixel(image, 63, 63)));
  // Framed with a small margin: the square fills most of the picture.
  EXPECT_GT(count_covered(image), 64 * 64 * 3 / 4);
}

TEST(RenderMesh, FramingDoesNotDependOnPositionOrScale) {
  RenderOptions o = front_view();
  o.draw_boundary = false;
  const int unit = count_covered(render_mesh(square({0, 0, 0}, 1), o));
  const int far_small = count_covered(render_mesh(square({1000, -50, 3}, 0.001f), o));
  EXPECT_NEAR(far_small, unit, 64 * 2);
}

TEST(RenderMesh, EmptyMeshIsAllBackground) {
  const Image image = render_mesh(Mesh{}, front_view());
  EXPECT_EQ(count_covered(image), 0);
  Mesh points_only;
  points_only.positions = {{0, 0, 0}, {1, 1, 1}};
  EXPECT_EQ(count_covered(render_mesh(points_only, front_view())), 0);
}

TEST(RenderMesh, OpenSquareShowsItsBoundaryInRed) {
  const Image image = render_mesh(square({0, 0, 0}, 2), front_view());
  EXPECT_GT(count_if(image, is_red), 4 * 40);
  EXPECT_FALSE(is_red(pixel(image, 32, 32)));
}

TEST(RenderMesh, NoBoundaryOptionDrawsNoRed) {
  RenderOptions o = front_view();
  o.draw_boundary = false;
  EXPECT_EQ(count_if(render_mesh(square({0, 0, 0}, 2), o), is_red), 0);
}

TEST(RenderMesh, ClosedCubeHasNoRedFromAnyView) {
  const Mesh closed = cube({-1, -1, -1}, {1, 1, 1});
  for (const float az : {0.0f, 30.0f, 135.0f, -100.0f})
    for (const float el : {-90.0f, -40.0f, 0.0f, 20.0f, 90.0f}) {
      RenderOptions o = front_view(96);
      o.azimuth_deg = az;
      o.elevation_deg = el;
      const Image image = render_mesh(closed, o);
      EXPECT_EQ(count_if(image, is_red), 0) << "az " << az << " el " << el;
      EXPECT_GT(count_covered(image), 96 * 96 / 4) << "az " << az << " el " << el;
    }
}

TEST(RenderMesh, CubeWithAHoleFacingTheCameraShowsRed) {
  RenderOptions o = front_view(96);
  o.azimuth_deg = 20;
  o.elevation_deg = 15;
  EXPECT_GT(count_if(render_mesh(cube({-1, -1, -1}, {1, 1, 1}, true), o), is_red), 100);
}

TEST(RenderMesh, BoundaryHiddenBehindAClosedMeshIsNotDrawn) {
  // The open square lies behind the big cube, seen from +z.
  const Mesh scene = concat(cube({-2, -2, 0}, {2, 2, 2}), square({0, 0, -3}, 1));
  EXPECT_EQ(count_if(render_mesh(scene, front_view()), is_red), 0);
  // Seen from behind (-z) the square is in front and its boundary shows.
  RenderOptions back = front_view();
  back.azimuth_deg = 180;
  EXPECT_GT(count_if(render_mesh(scene, back), is_red), 20);
}

TEST(RenderMesh, YIsUpOnTheScreen) {
  // A triangle with its apex at +y: wide at the bottom, narrow at the top.
  Mesh tri;
  tri.positions = {{-1, 0, 0}, {1, 0, 0}, {0, 2, 0}};
  tri.triangles = {{0, 1, 2}};
  RenderOptions o = front_view();
  o.draw_boundary = false;
  const Image image = render_mesh(tri, o);
  auto covered_in_row = [&](int y) {
    int n = 0;
    for (int x = 0; x < image.width; ++x) n += is_background(pixel(image, x, y)) ? 0 : 1;
    return n;
  };
  EXPECT_GT(covered_in_row(56), 3 * covered_in_row(10));
  EXPECT_GT(covered_in_row(10), 0);
}

TEST(RenderMesh, XIsRightAtAzimuthZero) {
  // A closed cube at -x and an open square at +x: only the right half of
  // the picture may hold red.
  const Mesh scene = concat(cube({-1.5f, -0.5f, -0.5f}, {-0.5f, 0.5f, 0.5f}), square({1, 0, 0}, 1));
  const Image image = render_mesh(scene, front_view());
  int red_left = 0, red_right = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (is_red(pixel(image, x, y))) ++(x < image.width / 2 ? red_left : red_right);
  EXPECT_EQ(red_left, 0);
  EXPECT_GT(red_right, 20);
}

TEST(RenderMesh, FrontAndBackFacesAreBothLitInDifferentMaterials) {
  RenderOptions o = front_view();
  o.draw_boundary = false;
  const Rgb front = pixel(render_mesh(square({0, 0, 0}, 1), o), 32, 32);
  const Rgb back = pixel(render_mesh(square({0, 0, 0}, 1, 2, true), o), 32, 32);
  EXPECT_FALSE(is_background(front));
  EXPECT_FALSE(is_background(back));
  EXPECT_GT(front.r, front.b);  // warm clay outside
  EXPECT_GT(back.b, back.r);    // cool grey inside
}

TEST(RenderMesh, PositiveAzimuthTurnsTheCameraTowardsPlusX) {
  // A square facing +x is seen from its front at azimuth 90, its back at -90.
  RenderOptions o = front_view();
  o.draw_boundary = false;
  o.azimuth_deg = 90;
  const Rgb from_plus_x = pixel(render_mesh(square({0, 0, 0}, 1, 0), o), 32, 32);
  o.azimuth_deg = -90;
  const Rgb from_minus_x = pixel(render_mesh(square({0, 0, 0}, 1, 0), o), 32, 32);
  EXPECT_GT(from_plus_x.r, from_plus_x.b);
  EXPECT_GT(from_minus_x.b, from_minus_x.r);
}

TEST(RenderMesh, PositiveElevationLooksFromAbove) {
  RenderOptions o = front_view();
  o.draw_boundary = false;
  o.elevation_deg = 90;
  const Rgb from_above = pixel(render_mesh(square({0, 0, 0}, 1, 1), o), 32, 32);
  o.elevation_deg = -60;
  const Rgb from_below = pixel(render_mesh(square({0, 0, 0}, 1, 1), o), 32, 32);
  EXPECT_GT(from_above.r, from_above.b);
  EXPECT_GT(from_below.b, from_below.r);
}

TEST(RenderMesh, SquareSeenEdgeOnCoversAlmostNothing) {
  RenderOptions o = front_view();
  o.draw_boundary = false;
  o.azimuth_deg = 90;
  EXPECT_LT(count_covered(render_mesh(square({0, 0, 0}, 1), o)), 64 * 2);
}

TEST(RenderMesh, CaptionDrawsInTheTopLeftCorner) {
  RenderOptions o = front_view(128);
  o.caption = "bunny 42";
  const Image image = render_mesh(Mesh{}, o);
  const int covered = count_covered(image);
  EXPECT_GT(covered, 20);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (!is_background(pixel(image, x, y))) {
        EXPECT_LT(x, 64);
        EXPECT_LT(y, 24);
      }
}

TEST(RenderMesh, CaptionDoesNotCoverTheMesh) {
  RenderOptions o = front_view(128);
  o.draw_boundary = false;
  o.caption = "MMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMMM";
  const Image image = render_mesh(square({0, 0, 0}, 1), o);
  int caption_bottom = -1;
  int mesh_top = image.height;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const Rgb p = pixel(image, x, y);
      if (p.r == kCaptionRgb[0] && p.g == kCaptionRgb[1] && p.b == kCaptionRgb[2])
        caption_bottom = std::max(caption_bottom, y);
      else if (!is_background(p))
        mesh_top = std::min(mesh_top, y);
    }
  EXPECT_GE(caption_bottom, 0);
  EXPECT_LT(mesh_top, image.height);
  EXPECT_LT(caption_bottom, mesh_top);
}

TEST(RenderMesh, BadSizeThrowsInputError) {
  const Mesh m = square({0, 0, 0}, 1);
  for (const auto& [w, h] : {std::pair{15, 64}, {64, 15}, {8193, 64}, {64, 0}, {-5, 64}}) {
    RenderOptions o = front_view();
    o.width = w;
    o.height = h;
    EXPECT_THROW(render_mesh(m, o), InputError) << w << "x" << h;
  }
}

TEST(RenderMesh, BadAnglesThrowInputError) {
  const Mesh m = square({0, 0, 0}, 1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (const auto& [az, el] : {std::pair{nan, 0.0f}, {inf, 0.0f}, {0.0f, 90.5f}, {0.0f, -91.0f}, {0.0f, nan}}) {
    RenderOptions o = front_view();
    o.azimuth_deg = az;
    o.elevation_deg = el;
    EXPECT_THROW(render_mesh(m, o), InputError) << az << "," << el;
  }
}

TEST(RenderMesh, VertexIndexOutOfRangeThrowsNamingTheTriangle) {
  Mesh m = square({0, 0, 0}, 1);
  m.triangles[1][2] = 4;
  try {
    render_mesh(m, front_view());
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("triangle 1"), std::string::npos) << e.what();
  }
}

TEST(RenderMesh, NonFiniteVertexThrowsInputError) {
  Mesh m = square({0, 0, 0}, 1);
  m.positions[2].y = std::numeric_limits<float>::infinity();
  EXPECT_THROW(render_mesh(m, front_view()), InputError);
}

TEST(RenderMesh, DegenerateMeshRendersWithoutThrowing) {
  Mesh m;
  m.positions = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}};
  m.triangles = {{0, 1, 2}, {0, 0, 0}};
  const Image image = render_mesh(m, front_view());
  EXPECT_EQ(image.width, 64);
}

}  // namespace
}  // namespace holefill::render
