// render_mesh: an orthographic software z-buffer renderer with flat,
// two-sided shading and boundary edges drawn on top of the surface.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>

#include "render/render.h"

namespace holefill::render {

namespace {

constexpr int kMinSide = 16;
constexpr int kMaxSide = 8192;
// Supersampling doubles each side; above this many output pixels it would
// cost gigabytes (8192^2 * 4 samples * 7 bytes), so big images get none.
constexpr std::int64_t kMaxSupersampledPixels = std::int64_t{2048} * 2048;
constexpr float kMarginFraction = 0.05f;    // of the shorter side, each border
constexpr float kBoundaryRadiusPx = 1.25f;  // output pixels: lines ~2.5 px wide

// Materials, linear-ish RGB in [0, 1]: a light clay for the outside and a
// cooler, darker grey for the inside, so one sees into a hole at a glance.
constexpr Vec3f kFrontAlbedo{0.86f, 0.80f, 0.72f};
constexpr Vec3f kBackAlbedo{0.62f, 0.65f, 0.72f};
constexpr float kAmbient = 0.12f;
constexpr float kHeadLight = 0.45f;
constexpr float kKeyLight = 0.58f;

struct Camera {
  Vec3f centre;        // world point at the middle of the framed box
  Vec3f right;         // world direction of screen +x
  Vec3f up;            // world direction of screen -y (image rows go down)
  Vec3f toward;        // world direction from the object to the camera
  float scale = 1;     // pixels per world unit
  float offset_x = 0;  // pixel position of `centre`
  float offset_y = 0;

  // Screen x, y in pixels (y down) and depth (larger is farther).
  Vec3f project(Vec3f p) const {
    const Vec3f d = p - centre;
    return {offset_x + dot(d, right) * scale, offset_y - dot(d, up) * scale, -dot(d, toward)};
  }
};

std::uint8_t to_byte(float v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

void validate(const Mesh& mesh, const RenderOptions& opts) {
  auto side = [](const char* what, int v) {
    if (v < kMinSide || v > kMaxSide)
      throw InputError(std::string("render_mesh: ") + what + " " + std::to_string(v) + " not in [" +
                       std::to_string(kMinSide) + ", " + std::to_string(kMaxSide) + "]");
  };
  side("width", opts.width);
  side("height", opts.height);
  if (!std::isfinite(opts.azimuth_deg)) throw InputError("render_mesh: azimuth_deg is not finite");
  if (!(opts.elevation_deg >= -90.0f && opts.elevation_deg <= 90.0f))
    throw InputError("render_mesh: elevation_deg " + std::to_string(opts.elevation_deg) + " not in [-90, 90]");
  const std::size_t n = mesh.positions.size();
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (const std::uint32_t v : mesh.triangles[t]) {
      if (v >= n)
        throw InputError("render_mesh: triangle " + std::to_string(t) + ": vertex index " + std::to_string(v) +
                         " >= vertex count " + std::to_string(n));
      const Vec3f p = mesh.positions[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        throw InputError("render_mesh: triangle " + std::to_string(t) + ": vertex " + std::to_string(v) +
                         " is not finite");
    }
}

// Edges that belong to exactly one triangle, as vertex pairs.
std::vector<std::pair<std::uint32_t, std::uint32_t>> boundary_edges(const Mesh& mesh) {
  std::vector<std::uint64_t> keys;
  keys.reserve(mesh.triangles.size() * 3);
  for (const auto& tri : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = tri[k];
      const std::uint32_t b = tri[(k + 1) % 3];
      if (a == b) continue;  // a degenerate triangle has no such edge
      keys.push_back((std::uint64_t{std::min(a, b)} << 32) | std::max(a, b));
    }
  std::sort(keys.begin(), keys.end());
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    if (j - i == 1)
      edges.emplace_back(static_cast<std::uint32_t>(keys[i] >> 32), static_cast<std::uint32_t>(keys[i] & 0xffffffffu));
    i = j;
  }
  return edges;
}

// The supersampled frame: colour and depth per sample.
class Rasterizer {
 public:
  Rasterizer(int width, int height)
      : width_(width),
        height_(height),
        colour_(static_cast<std::size_t>(width) * height * 3),
        depth_(static_cast<std::size_t>(width) * height, std::numeric_limits<float>::infinity()) {
    for (std::size_t i = 0; i < colour_.size(); i += 3) {
      colour_[i] = kBackgroundRgb[0];
      colour_[i + 1] = kBackgroundRgb[1];
      colour_[i + 2] = kBackgroundRgb[2];
    }
  }

  // Fills the triangle (screen x, y, depth) with one colour, depth-tested.
  void fill_triangle(Vec3f a, Vec3f b, Vec3f c, std::array<std::uint8_t, 3> rgb) {
    float area = edge(a, b, c.x, c.y);
    if (area == 0 || !std::isfinite(area)) return;
    if (area < 0) {
      std::swap(b, c);
      area = -area;
    }
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x, b.x, c.x}))));
    const int x1 = std::min(width_ - 1, static_cast<int>(std::ceil(std::max({a.x, b.x, c.x}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y, b.y, c.y}))));
    const int y1 = std::min(height_ - 1, static_cast<int>(std::ceil(std::max({a.y, b.y, c.y}))));
    const float inv_area = 1.0f / area;
    for (int y = y0; y <= y1; ++y) {
      const float py = static_cast<float>(y) + 0.5f;
      for (int x = x0; x <= x1; ++x) {
        const float px = static_cast<float>(x) + 0.5f;
        // Inclusive tests: a sample on a shared edge is drawn by both
        // triangles (same depth), never by neither, so no cracks appear.
        const float w0 = edge(b, c, px, py);
        if (w0 < 0) continue;
        const float w1 = edge(c, a, px, py);
        if (w1 < 0) continue;
        const float w2 = edge(a, b, px, py);
        if (w2 < 0) continue;
        const float z = (w0 * a.z + w1 * b.z + w2 * c.z) * inv_area;
        const std::size_t i = static_cast<std::size_t>(y) * width_ + x;
        if (z < depth_[i]) {
          depth_[i] = z;
          put(i, rgb);
        }
      }
    }
  }

  // Draws a segment `radius` samples thick (a capsule) where it is no more
  // than `bias` behind the surface already drawn.
  void draw_segment(Vec3f a, Vec3f b, float radius, float bias, std::array<std::uint8_t, 3> rgb) {
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min(a.x, b.x) - radius)));
    const int x1 = std::min(width_ - 1, static_cast<int>(std::ceil(std::max(a.x, b.x) + radius)));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min(a.y, b.y) - radius)));
    const int y1 = std::min(height_ - 1, static_cast<int>(std::ceil(std::max(a.y, b.y) + radius)));
    const float dx = b.x - a.x;
    const float dy = b.y - a.y;
    const float len2 = dx * dx + dy * dy;
    const float r2 = radius * radius;
    for (int y = y0; y <= y1; ++y) {
      const float py = static_cast<float>(y) + 0.5f;
      for (int x = x0; x <= x1; ++x) {
        const float px = static_cast<float>(x) + 0.5f;
        float t = len2 > 0 ? ((px - a.x) * dx + (py - a.y) * dy) / len2 : 0.0f;
        t = std::clamp(t, 0.0f, 1.0f);
        const float ex = a.x + t * dx - px;
        const float ey = a.y + t * dy - py;
        if (ex * ex + ey * ey > r2) continue;
        const float z = a.z + t * (b.z - a.z);
        const std::size_t i = static_cast<std::size_t>(y) * width_ + x;
        if (z <= depth_[i] + bias) put(i, rgb);
      }
    }
  }

  // Averages factor x factor blocks of samples into `out`.
  void resolve(Image& out, int factor) const {
    const int n = factor * factor;
    for (int y = 0; y < out.height; ++y)
      for (int x = 0; x < out.width; ++x) {
        int sum[3] = {0, 0, 0};
        for (int sy = 0; sy < factor; ++sy)
          for (int sx = 0; sx < factor; ++sx) {
            const std::size_t i = (static_cast<std::size_t>(y * factor + sy) * width_ + (x * factor + sx)) * 3;
            for (int k = 0; k < 3; ++k) sum[k] += colour_[i + k];
          }
        out.set(x, y, static_cast<std::uint8_t>((sum[0] + n / 2) / n), static_cast<std::uint8_t>((sum[1] + n / 2) / n),
                static_cast<std::uint8_t>((sum[2] + n / 2) / n));
      }
  }

 private:
  static float edge(Vec3f a, Vec3f b, float px, float py) {
    return (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x);
  }
  void put(std::size_t i, std::array<std::uint8_t, 3> rgb) {
    colour_[i * 3] = rgb[0];
    colour_[i * 3 + 1] = rgb[1];
    colour_[i * 3 + 2] = rgb[2];
  }

  int width_;
  int height_;
  std::vector<std::uint8_t> colour_;
  std::vector<float> depth_;
};

}  // namespace

Image render_mesh(const Mesh& mesh, const RenderOptions& opts) {
  validate(mesh, opts);
  Image image(opts.width, opts.height, kBackgroundRgb[0], kBackgroundRgb[1], kBackgroundRgb[2]);

  const int text_scale = std::clamp(static_cast<int>(std::lround(std::min(opts.width, opts.height) / 400.0)), 1, 8);
  const int text_margin = 4 * text_scale;
  int caption_band = 0;  // output pixels kept free at the top for the caption
  if (!opts.caption.empty()) {
    const int lines = 1 + static_cast<int>(std::count(opts.caption.begin(), opts.caption.end(), '\n'));
    caption_band = text_margin + ((lines - 1) * kLineAdvance + kGlyphHeight) * text_scale;
  }

  if (!mesh.triangles.empty()) {
    Vec3f lo{std::numeric_limits<float>::max(), std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
    Vec3f hi = -lo;
    for (const auto& tri : mesh.triangles)
      for (const std::uint32_t v : tri) {
        const Vec3f p = mesh.positions[v];
        for (int k = 0; k < 3; ++k) {
          lo[k] = std::min(lo[k], p[k]);
          hi[k] = std::max(hi[k], p[k]);
        }
      }

    const int factor = std::int64_t{opts.width} * opts.height <= kMaxSupersampledPixels ? 2 : 1;
    const int w = opts.width * factor;
    const int h = opts.height * factor;

    constexpr float kDegToRad = std::numbers::pi_v<float> / 180.0f;
    const float az = opts.azimuth_deg * kDegToRad;
    const float el = opts.elevation_deg * kDegToRad;
    Camera cam;
    cam.centre = (lo + hi) * 0.5f;
    cam.toward = {std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el)};
    // Right does not depend on the elevation, so looking straight up or
    // down (elevation +-90) stays well defined.
    cam.right = {std::cos(az), 0.0f, -std::sin(az)};
    cam.up = normalized(cross(cam.right, -cam.toward));

    // Frame the mesh's bounding box in screen space (the extent of the
    // projected vertices): the projected corners of the 3D box would leave
    // much empty space in oblique views.
    float min_x = std::numeric_limits<float>::max(), max_x = -min_x;
    float min_y = min_x, max_y = -min_x;
    for (const auto& tri : mesh.triangles)
      for (const std::uint32_t v : tri) {
        const Vec3f d = mesh.positions[v] - cam.centre;
        const float u = dot(d, cam.right);
        const float w = dot(d, cam.up);
        min_x = std::min(min_x, u);
        max_x = std::max(max_x, u);
        min_y = std::min(min_y, w);
        max_y = std::max(max_y, w);
      }
    const float margin = kMarginFraction * static_cast<float>(std::min(w, h));
    const float top = static_cast<float>(caption_band * factor) + margin;
    const float avail_w = std::max(1.0f, static_cast<float>(w) - 2 * margin);
    const float avail_h = std::max(1.0f, static_cast<float>(h) - top - margin);
    const float ext_x = max_x - min_x;
    const float ext_y = max_y - min_y;
    const float diag = norm(hi - lo);
    const float tiny = 1e-6f * std::max(diag, std::numeric_limits<float>::min());
    float scale = 1.0f;
    if (ext_x > tiny && ext_y > tiny)
      scale = std::min(avail_w / ext_x, avail_h / ext_y);
    else if (ext_x > tiny)
      scale = avail_w / ext_x;
    else if (ext_y > tiny)
      scale = avail_h / ext_y;
    else if (diag > 0)
      scale = std::min(avail_w, avail_h) / diag;
    cam.scale = scale;
    cam.offset_x = margin + 0.5f * avail_w - 0.5f * (min_x + max_x) * scale;
    cam.offset_y = top + 0.5f * avail_h + 0.5f * (min_y + max_y) * scale;

    // A head light keeps every visible face lit; a key light from the upper
    // left (in view space) gives the relief its shadow side.
    const Vec3f head = cam.toward;
    const Vec3f key = normalized(cam.right * -0.5f + cam.up * 0.8f + cam.toward * 0.6f);

    Rasterizer raster(w, h);
    std::vector<Vec3f> screen(mesh.positions.size());
    for (const auto& tri : mesh.triangles)
      for (const std::uint32_t v : tri) screen[v] = cam.project(mesh.positions[v]);
    for (const auto& tri : mesh.triangles) {
      const Vec3f p0 = mesh.positions[tri[0]];
      Vec3f n = normalized(cross(mesh.positions[tri[1]] - p0, mesh.positions[tri[2]] - p0));
      if (n == Vec3f{}) continue;  // degenerate: covers no area
      Vec3f albedo = kFrontAlbedo;
      if (dot(n, cam.toward) < 0) {  // two-sided: light the side we see
        n = -n;
        albedo = kBackAlbedo;
      }
      const float light =
          kAmbient + kHeadLight * std::max(0.0f, dot(n, head)) + kKeyLight * std::max(0.0f, dot(n, key));
      raster.fill_triangle(screen[tri[0]], screen[tri[1]], screen[tri[2]],
                           {to_byte(albedo.x * light), to_byte(albedo.y * light), to_byte(albedo.z * light)});
    }

    if (opts.draw_boundary) {
      const float radius = kBoundaryRadiusPx * static_cast<float>(factor);
      // The line's own depth matches the surface at its centre; off-centre
      // samples see the surface slope away, so allow two line widths of
      // slope plus a little of the object's size.
      const float bias = 4.0f * radius / scale + 2e-3f * diag;
      for (const auto& [a, b] : boundary_edges(mesh))
        raster.draw_segment(screen[a], screen[b], radius, bias, kBoundaryRgb);
    }
    raster.resolve(image, factor);
    for (const Marker& marker : opts.markers) {
      const Vec3f at = cam.project(marker.position) / static_cast<float>(factor);
      const float ring = 6.0f * static_cast<float>(text_scale) + 4.0f;
      // A ring two pixels wide, then the label to its upper right.
      for (int dy = -static_cast<int>(ring) - 2; dy <= static_cast<int>(ring) + 2; ++dy)
        for (int dx = -static_cast<int>(ring) - 2; dx <= static_cast<int>(ring) + 2; ++dx) {
          const float r = std::sqrt(static_cast<float>(dx * dx + dy * dy));
          if (std::abs(r - ring) <= 1.0f)
            image.set(static_cast<int>(std::lround(at.x)) + dx, static_cast<int>(std::lround(at.y)) + dy, kMarkerRgb[0],
                      kMarkerRgb[1], kMarkerRgb[2]);
        }
      if (!marker.label.empty())
        draw_text(image, static_cast<int>(at.x + ring), static_cast<int>(at.y - ring - kGlyphHeight * text_scale),
                  marker.label, kMarkerRgb[0], kMarkerRgb[1], kMarkerRgb[2], text_scale);
    }
  }

  if (!opts.caption.empty())
    draw_text(image, text_margin, text_margin, opts.caption, kCaptionRgb[0], kCaptionRgb[1], kCaptionRgb[2],
              text_scale);
  return image;
}

}  // namespace holefill::render
