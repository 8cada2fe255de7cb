// Volumetric merging (Curless & Levoy 1996) by depth images: every scan is
// rendered once into an orthographic depth image of its own frame, then every
// (y, z) line of the volume is filled by walking each scan's image along the
// line's projection, which is affine in x. Only one line of accumulators per
// worker is ever dense.
#include "merge/merge.h"
#include "core/parallel.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace holefill::merge {

namespace detail {
namespace {
std::atomic<bool> vector_voxel_loop{true};
}  // namespace
void use_vector_voxel_loop(bool on) { vector_voxel_loop.store(on); }
}  // namespace detail

namespace {

constexpr float kNoSurface = -std::numeric_limits<float>::infinity();
// Bilinear depth only where the four pixels around a sample agree within
// this many voxels; beyond it they straddle an occlusion edge, where
// interpolating would invent a surface between two layers.
constexpr float kMaxBilinearSpreadVoxels = 2.0f;
// Keeps one depth image within ~200 MB however small the voxel is.
constexpr double kMaxImagePixels = 16.0 * 1024 * 1024;
constexpr int kMaxDimVoxels = volume::kMaxDimension;
// The stored weight has 1/256 steps; a SEEN voxel never rounds to weight 0.
constexpr float kMinStoredWeight = 1.0f / volume::kWeightUnitsPerOne;

// One scan rendered along its z: pixel (c, r) samples scan-frame (x, y) =
// (u0_m + c * pixel_m, v0_m + r * pixel_m). Depths are scan-frame z in voxel
// units. The border pixels are never surface, so a bilinear lookup needs no
// range check beyond the image.
struct DepthImage {
  // The pixels held: a window of the scan's whole image (full_width x
  // full_height pixels), from pixel (col0, row0), width x height. Pixels
  // outside it are never looked up: it covers every pixel (with the
  // neighbours that bilinear lookups and the carving margin read) that a
  // voxel of the merged region maps to.
  int width = 0, height = 0;
  int col0 = 0, row0 = 0, full_width = 0, full_height = 0;
  double u0_m = 0, v0_m = 0, pixel_m = 1;
  float min_depth_vox = 0, max_depth_vox = 0;
  // Depth and confidence side by side: the voxel loop reads both of a
  // pixel, while the normals are read only inside the ramp.
  struct Sample {
    float depth_vox = kNoSurface;  // scan-frame z / voxel size
    float confidence = 0;
  };
  std::vector<Sample> samples;
  // World-frame normal x 127 in [0..2]; [3] = 1 where carving is allowed
  // (the surface covers the pixel's carve_margin neighbourhood).
  std::vector<std::array<std::int8_t, 4>> normal_q;

  // Voxel index (i, j, k) to image coordinates: (fu, fv, z) =
  // to_image[row] . (i, j, k, 1), fu and fv in pixels, z in voxels.
  std::array<std::array<double, 4>, 3> to_image{};

  // A min-max pyramid of the image: level l holds, per block of
  // 2^(kFinestBlockShift + l) pixels on a side, the bounds below, up to the
  // level of one block. A run of voxels whose nearest pixels all lie in
  // blocks that put it far in front of (or far behind) the surface is carved
  // (or skipped) whole, without its per-voxel lookups.
  struct Block {
    // The largest depth of the block's pixels if every one may carve (and
    // so has a surface), else +inf: a voxel farther in front than this may
    // be carved by any of them.
    float carve_depth = -std::numeric_limits<float>::infinity();
    // The smallest depth of a surface pixel (+inf if none).
    float min_depth = std::numeric_limits<float>::infinity();
    void add(const Block& b) {
      carve_depth = std::max(carve_depth, b.carve_depth);
      min_depth = std::min(min_depth, b.min_depth);
    }
  };
  struct Level {
    int blocks_x = 0, blocks_y = 0;
    std::vector<Block> blocks;  // row-major
  };
  static constexpr int kFinestBlockShift = 2;
  std::vector<Level> pyramid;
  bool is_empty() const { return width == 0; }
};

std::string scan_label(const scan::AlignedScan& s, std::size_t index) {
  return s.scan.name.empty() ? "scan #" + std::to_string(index) : s.scan.name;
}

void validate_scan(const scan::AlignedScan& s, std::size_t index) {
  const std::size_t n = s.mesh.mesh.positions.size();
  const std::string label = "merge: " + scan_label(s, index);
  if (s.mesh.normals.size() != n)
    throw InputError(label + ": mesh has " + std::to_string(s.mesh.normals.size()) + " normals for " +
                     std::to_string(n) + " vertices");
  if (s.mesh.confidence.size() != n)
    throw InputError(label + ": mesh has " + std::to_string(s.mesh.confidence.size()) + " confidences for " +
                     std::to_string(n) + " vertices");
  for (std::size_t v = 0; v < n; ++v) {
    const Vec3f p = s.mesh.mesh.positions[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw InputError(label + ": vertex " + std::to_string(v) + ": position not finite");
    if (!std::isfinite(s.mesh.confidence[v]))
      throw InputError(label + ": vertex " + std::to_string(v) + ": confidence not finite");
  }
  for (std::size_t t = 0; t < s.mesh.mesh.triangles.size(); ++t)
    for (std::uint32_t v : s.mesh.mesh.triangles[t])
      if (v >= n)
        throw InputError(label + ": triangle " + std::to_string(t) + ": vertex " + std::to_string(v) +
                         " >= vertex count " + std::to_string(n));
  for (float c : s.to_world.q)
    if (!std::isfinite(c)) throw InputError(label + ": transform quaternion not finite");
  if (!std::isfinite(s.to_world.t.x) || !std::isfinite(s.to_world.t.y) || !std::isfinite(s.to_world.t.z))
    throw InputError(label + ": transform translation not finite");
}

// A number for a message, as %g writes it: 0.0005, 1e-300 (std::to_string
// would write 0.000500 and 0.000000).
std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

void validate_options(const MergeOptions& opts) {
  if (!(opts.voxel_size_m > 0) || !std::isfinite(opts.voxel_size_m))
    throw InputError("merge: voxel_size_m: " + number(opts.voxel_size_m) + " is not a finite length > 0");
  if (!(opts.ramp_voxels >= 1 && opts.ramp_voxels <= 16))
    throw InputError("merge: ramp_voxels: " + std::to_string(opts.ramp_voxels) + " not in [1, 16]");
  if (!(opts.carve_margin_voxels >= 0 && opts.carve_margin_voxels <= 8))
    throw InputError("merge: carve_margin_voxels: " + std::to_string(opts.carve_margin_voxels) + " not in [0, 8]");
  if (!(opts.deep_back_voxels >= 0) || !std::isfinite(opts.deep_back_voxels))
    throw InputError("merge: deep_back_voxels: " + std::to_string(opts.deep_back_voxels) + " is not finite >= 0");
  if (!(opts.weak_carve_voxels >= 0) || !std::isfinite(opts.weak_carve_voxels))
    throw InputError("merge: weak_carve_voxels: " + std::to_string(opts.weak_carve_voxels) + " is not finite >= 0");
  if (!(opts.disagreement_ratio >= 0 && opts.disagreement_ratio <= 1))
    throw InputError("merge: disagreement_ratio: " + std::to_string(opts.disagreement_ratio) + " not in [0, 1]");
  if (!(opts.margin_voxels >= 0) || !std::isfinite(opts.margin_voxels))
    throw InputError("merge: margin_voxels: " + std::to_string(opts.margin_voxels) + " is not finite >= 0");
  if (opts.threads < 0) throw InputError("merge: threads: " + std::to_string(opts.threads) + " < 0");
  if (opts.bounds_m) {
    const auto& [lo, hi] = *opts.bounds_m;
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(lo[a]) || !std::isfinite(hi[a]) || !(lo[a] < hi[a]))
        throw InputError("merge: bounds_m: axis " + std::to_string(a) + ": min " + std::to_string(lo[a]) +
                         " is not < max " + std::to_string(hi[a]));
  }
}

struct Grid {
  Dims dims;
  std::array<double, 3> origin_m{};
};

Grid make_grid(std::span<const scan::AlignedScan> scans, const MergeOptions& opts) {
  if (opts.grid) return {opts.grid->dims, opts.grid->origin_m};
  std::array<double, 3> lo{}, hi{};
  double margin_m = 0;
  if (opts.bounds_m) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = (*opts.bounds_m)[0][a];
      hi[a] = (*opts.bounds_m)[1][a];
    }
  } else {
    lo.fill(std::numeric_limits<double>::infinity());
    hi.fill(-std::numeric_limits<double>::infinity());
    for (const scan::AlignedScan& s : scans)
      for (const Vec3f& p : s.mesh.mesh.positions) {
        const Vec3f w = s.to_world.to_world(p);
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::min(lo[a], double{w[a]});
          hi[a] = std::max(hi[a], double{w[a]});
        }
      }
    if (!(lo[0] <= hi[0])) throw InputError("merge: the scans have no vertices and bounds_m is not set");
    margin_m = opts.margin_voxels * opts.voxel_size_m;
  }
  Grid grid;
  std::array<int, 3> n{};
  for (int a = 0; a < 3; ++a) {
    grid.origin_m[a] = lo[a] - margin_m;
    const double cells = std::ceil((hi[a] + margin_m - grid.origin_m[a]) / opts.voxel_size_m - 1e-4);
    if (!(cells + 1 <= kMaxDimVoxels))
      throw InputError("merge: voxel_size_m: " + number(opts.voxel_size_m) + " m gives more than " +
                       std::to_string(kMaxDimVoxels) + " voxels along " + "xyz"[a] + " (" + number(cells + 1) +
                       ": the box spans " + number(hi[a] + margin_m - grid.origin_m[a]) + " m)");
    n[a] = static_cast<int>(cells) + 1;
  }
  grid.dims = {n[0], n[1], n[2]};
  return grid;
}

// The box of the grid to merge: opts.region (checked against the grid) or
// the whole grid.
Box region_of(const Grid& grid, const MergeOptions& opts) {
  if (!opts.region) return Box::of(grid.dims);
  const Box& r = *opts.region;
  if (r.is_empty() || intersect(r, Box::of(grid.dims)) != r)
    throw InputError(
        fmt::format("merge: region: x {}..{}, y {}..{}, z {}..{} is empty or not inside the {} x {} x {} grid", r.x0,
                    r.x1, r.y0, r.y1, r.z0, r.z1, grid.dims.x, grid.dims.y, grid.dims.z));
  return r;
}

std::array<std::int8_t, 4> quantize_normal(Vec3f n) {
  n = normalized(n);
  auto q = [](float c) { return static_cast<std::int8_t>(std::lround(std::clamp(c, -1.0f, 1.0f) * 127.0f)); };
  return {q(n.x), q(n.y), q(n.z), 0};
}

// Sets normal_q[..][3] = 1 on the pixels whose (2r+1)^2 neighbourhood is
// all surface: a separable erosion of the surface mask by r pixels.
void mark_carvable(DepthImage& img, int r) {
  const int w = img.width, h = img.height;
  std::vector<std::uint8_t> rows(std::size_t(w) * h, 0);
  for (int y = 0; y < h; ++y) {
    int run = 0;  // surface pixels ending at x
    std::vector<int> runs(w);
    for (int x = 0; x < w; ++x)
      runs[x] = run = img.samples[std::size_t(y) * w + x].depth_vox != kNoSurface ? run + 1 : 0;
    // A pixel is kept if the run through it reaches r either way.
    int ahead = 0;
    for (int x = w - 1; x >= 0; --x) {
      ahead = runs[x] ? ahead + 1 : 0;
      rows[std::size_t(y) * w + x] = runs[x] > r && ahead > r;
    }
  }
  for (int x = 0; x < w; ++x) {
    int run = 0;
    std::vector<int> runs(h);
    for (int y = 0; y < h; ++y) runs[y] = run = rows[std::size_t(y) * w + x] ? run + 1 : 0;
    int ahead = 0;
    for (int y = h - 1; y >= 0; --y) {
      ahead = runs[y] ? ahead + 1 : 0;
      img.normal_q[std::size_t(y) * w + x][3] = runs[y] > r && ahead > r;
    }
  }
}

// The pyramid's level sizes for a width x height image: blocks of
// 2^(kFinestBlockShift + l) pixels, down to a single block.
std::vector<std::array<int, 2>> pyramid_shape(int width, int height) {
  std::vector<std::array<int, 2>> shape;
  for (int shift = DepthImage::kFinestBlockShift;; ++shift) {
    shape.push_back({((width - 1) >> shift) + 1, ((height - 1) >> shift) + 1});
    if (shape.back()[0] == 1 && shape.back()[1] == 1) return shape;
  }
}

// Fills img.pyramid from its depths and carvable flags.
void build_pyramid(DepthImage& img) {
  const std::vector<std::array<int, 2>> shape = pyramid_shape(img.width, img.height);
  img.pyramid.assign(shape.size(), {});
  for (std::size_t l = 0; l < shape.size(); ++l) {
    img.pyramid[l].blocks_x = shape[l][0];
    img.pyramid[l].blocks_y = shape[l][1];
    img.pyramid[l].blocks.assign(std::size_t(shape[l][0]) * shape[l][1], {});
  }
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const int fine = DepthImage::kFinestBlockShift;
  DepthImage::Level& finest = img.pyramid[0];
  for (int r = 0; r < img.height; ++r)
    for (int c = 0; c < img.width; ++c) {
      const std::size_t at = std::size_t(r) * img.width + c;
      const float d = img.samples[at].depth_vox;
      finest.blocks[std::size_t(r >> fine) * finest.blocks_x + (c >> fine)].add(
          {.carve_depth = img.normal_q[at][3] != 0 ? d : kInf, .min_depth = d != kNoSurface ? d : kInf});
    }
  for (std::size_t l = 1; l < img.pyramid.size(); ++l) {
    const DepthImage::Level& below = img.pyramid[l - 1];
    DepthImage::Level& level = img.pyramid[l];
    for (int by = 0; by < below.blocks_y; ++by)
      for (int bx = 0; bx < below.blocks_x; ++bx)
        level.blocks[std::size_t(by >> 1) * level.blocks_x + (bx >> 1)].add(
            below.blocks[std::size_t(by) * below.blocks_x + bx]);
  }
}

// Renders the scan's triangles at pixel centres, keeping the front-most
// (largest z) surface. Triangles are visited in order and a tie keeps the
// first, so the image is deterministic.
// The frame of a scan's depth image: the box of its triangles' vertices in
// the scan's (x, y), one empty pixel beyond on every side; width 0 for a
// scan with no triangles.
struct ImageFrame {
  int width = 0, height = 0;
  double u0_m = 0, v0_m = 0, pixel_m = 1;
};

ImageFrame image_frame(const scan::AlignedScan& s, double voxel_m) {
  ImageFrame f;
  const auto& positions = s.mesh.mesh.positions;
  if (s.mesh.mesh.triangles.empty()) return f;
  float lo_x = std::numeric_limits<float>::infinity(), lo_y = lo_x, hi_x = -lo_x, hi_y = -lo_x;
  for (const auto& tri : s.mesh.mesh.triangles)
    for (std::uint32_t v : tri) {
      lo_x = std::min(lo_x, positions[v].x);
      hi_x = std::max(hi_x, positions[v].x);
      lo_y = std::min(lo_y, positions[v].y);
      hi_y = std::max(hi_y, positions[v].y);
    }
  double pixel = 0.5 * std::max(voxel_m, double{s.mesh.grid_spacing_m});
  const double area_pixels = (double{hi_x} - lo_x) * (double{hi_y} - lo_y) / (pixel * pixel);
  if (area_pixels > kMaxImagePixels) pixel *= std::sqrt(area_pixels / kMaxImagePixels);
  f.pixel_m = pixel;
  f.u0_m = lo_x - pixel;
  f.v0_m = lo_y - pixel;
  f.width = static_cast<int>(std::ceil((hi_x - lo_x) / pixel)) + 3;
  f.height = static_cast<int>(std::ceil((hi_y - lo_y) / pixel)) + 3;
  return f;
}

// Voxel index -> world -> scan frame -> image, composed once into one
// affine map (to_image's rows: pixels u, v and depth in voxels); lines then
// step it in x.
std::array<std::array<double, 4>, 3> image_map(const scan::AlignedScan& s, const ImageFrame& frame, const Grid& grid,
                                               double voxel_m) {
  std::array<std::array<double, 4>, 3> m{};
  const Vec3f o_scan =
      s.to_world.to_scan(Vec3f{static_cast<float>(grid.origin_m[0]), static_cast<float>(grid.origin_m[1]),
                               static_cast<float>(grid.origin_m[2])});
  const std::array<double, 3> offset = {-frame.u0_m, -frame.v0_m, 0.0};
  const std::array<double, 3> scale = {1.0 / frame.pixel_m, 1.0 / frame.pixel_m, 1.0 / voxel_m};
  for (int a = 0; a < 3; ++a) {
    Vec3f e{};
    e[a] = 1.0f;
    const Vec3f col = s.to_world.direction_to_scan(e);  // world axis a in scan frame
    for (int row = 0; row < 3; ++row) m[row][a] = col[row] * voxel_m * scale[row];
  }
  for (int row = 0; row < 3; ++row) m[row][3] = (double{o_scan[row]} + offset[row]) * scale[row];
  return m;
}

// The range of the map's rows (u, v in pixels, depth in voxels) over the
// voxels of `region`: the map at its corners, a voxel beyond them (the map
// is affine, so these bound every voxel of it).
std::array<std::array<double, 2>, 3> map_range(const std::array<std::array<double, 4>, 3>& m, Box region) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::array<std::array<double, 2>, 3> range{{{kInf, -kInf}, {kInf, -kInf}, {kInf, -kInf}}};
  for (int c = 0; c < 8; ++c) {
    const double i = (c & 1) ? region.x1 + 1 : region.x0 - 1, j = (c & 2) ? region.y1 + 1 : region.y0 - 1,
                 k = (c & 4) ? region.z1 + 1 : region.z0 - 1;
    for (int row = 0; row < 3; ++row) {
      const double value = m[row][0] * i + m[row][1] * j + m[row][2] * k + m[row][3];
      range[row] = {std::min(range[row][0], value), std::max(range[row][1], value)};
    }
  }
  return range;
}

// The window of a frame's pixels that the voxels of `region` can read:
// their image positions (map_range), grown by the bilinear cell, the
// carving margin and slack for the voxel loop's float rounding, within the
// image. {col0, row0, width, height}; width 0 if the region maps outside
// the image.
std::array<int, 4> image_window(const std::array<std::array<double, 4>, 3>& m, const ImageFrame& frame, Box region,
                                int margin_px) {
  const auto [u, v, depth] = map_range(m, region);
  const double grow = margin_px + 4.0;
  const double c0 = std::max(0.0, std::floor(u[0] - grow)), c1 = std::min(frame.width - 1.0, std::ceil(u[1] + grow));
  const double r0 = std::max(0.0, std::floor(v[0] - grow)), r1 = std::min(frame.height - 1.0, std::ceil(v[1] + grow));
  if (!(c0 <= c1 && r0 <= r1)) return {0, 0, 0, 0};
  return {static_cast<int>(c0), static_cast<int>(r0), static_cast<int>(c1 - c0) + 1, static_cast<int>(r1 - r0) + 1};
}

// The carving margin in pixels of a frame.
int carve_margin_pixels(float carve_margin_voxels, double voxel_m, const ImageFrame& frame) {
  return static_cast<int>(std::ceil(carve_margin_voxels * voxel_m / frame.pixel_m));
}

// Renders the window of the scan's depth image that `region` of the grid
// reads (image_window); an empty image if it holds no surface.
DepthImage render_depth_image(const scan::AlignedScan& s, const Grid& grid, Box region, double voxel_m,
                              float carve_margin_voxels) {
  DepthImage img;
  const auto& positions = s.mesh.mesh.positions;
  const ImageFrame frame = image_frame(s, voxel_m);
  if (frame.width == 0) return img;
  const double pixel = frame.pixel_m;
  const int margin_px = carve_margin_pixels(carve_margin_voxels, voxel_m, frame);
  img.to_image = image_map(s, frame, grid, voxel_m);
  const auto [col0, row0, width, height] = image_window(img.to_image, frame, region, margin_px);
  if (width == 0) return {};
  img.pixel_m = pixel;
  img.u0_m = frame.u0_m;
  img.v0_m = frame.v0_m;
  img.full_width = frame.width;
  img.full_height = frame.height;
  img.col0 = col0;
  img.row0 = row0;
  img.width = width;
  img.height = height;
  const std::size_t count = std::size_t(img.width) * img.height;
  img.samples.assign(count, {});
  img.normal_q.assign(count, {0, 0, 0, 0});

  const float inv_pixel = static_cast<float>(1.0 / pixel);
  const float inv_voxel = static_cast<float>(1.0 / voxel_m);
  const float u0 = static_cast<float>(img.u0_m), v0 = static_cast<float>(img.v0_m);
  // Pixel centres inside the whole image's border and the window.
  const int c_min = std::max(1, col0), c_max = std::min(frame.width - 2, col0 + width - 1);
  const int r_min = std::max(1, row0), r_max = std::min(frame.height - 2, row0 + height - 1);
  for (const auto& tri : s.mesh.mesh.triangles) {
    float pu[3], pv[3], pz[3];
    for (int k = 0; k < 3; ++k) {
      const Vec3f& p = positions[tri[k]];
      pu[k] = (p.x - u0) * inv_pixel;
      pv[k] = (p.y - v0) * inv_pixel;
      pz[k] = p.z * inv_voxel;
    }
    const float area = (pu[1] - pu[0]) * (pv[2] - pv[0]) - (pu[2] - pu[0]) * (pv[1] - pv[0]);
    if (!(std::fabs(area) > 1e-12f)) continue;  // seen edge-on: covers no pixel centre
    const float inv_area = 1.0f / area;
    const int c_lo = std::max(c_min, static_cast<int>(std::ceil(std::min({pu[0], pu[1], pu[2]}))));
    const int c_hi = std::min(c_max, static_cast<int>(std::floor(std::max({pu[0], pu[1], pu[2]}))));
    const int r_lo = std::max(r_min, static_cast<int>(std::ceil(std::min({pv[0], pv[1], pv[2]}))));
    const int r_hi = std::min(r_max, static_cast<int>(std::floor(std::max({pv[0], pv[1], pv[2]}))));
    // A small tolerance on the barycentrics so that a pixel centre on a
    // shared edge is never missed by both triangles.
    constexpr float kEdgeEps = -1e-5f;
    for (int r = r_lo; r <= r_hi; ++r)
      for (int c = c_lo; c <= c_hi; ++c) {
        const float x = static_cast<float>(c), y = static_cast<float>(r);
        const float b0 = ((pu[1] - x) * (pv[2] - y) - (pu[2] - x) * (pv[1] - y)) * inv_area;
        const float b1 = ((pu[2] - x) * (pv[0] - y) - (pu[0] - x) * (pv[2] - y)) * inv_area;
        const float b2 = 1.0f - b0 - b1;
        if (b0 < kEdgeEps || b1 < kEdgeEps || b2 < kEdgeEps) continue;
        const float z = b0 * pz[0] + b1 * pz[1] + b2 * pz[2];
        const std::size_t at = std::size_t(r - row0) * img.width + (c - col0);
        if (!(z > img.samples[at].depth_vox)) continue;
        img.samples[at].depth_vox = z;
        img.samples[at].confidence = std::max(
            0.0f, b0 * s.mesh.confidence[tri[0]] + b1 * s.mesh.confidence[tri[1]] + b2 * s.mesh.confidence[tri[2]]);
        const Vec3f n_scan = b0 * s.mesh.normals[tri[0]] + b1 * s.mesh.normals[tri[1]] + b2 * s.mesh.normals[tri[2]];
        img.normal_q[at] = quantize_normal(s.to_world.direction_to_world(n_scan));
      }
  }
  img.min_depth_vox = std::numeric_limits<float>::infinity();
  img.max_depth_vox = -std::numeric_limits<float>::infinity();
  for (const DepthImage::Sample& sample : img.samples)
    if (const float d = sample.depth_vox; d != kNoSurface) {
      img.min_depth_vox = std::min(img.min_depth_vox, d);
      img.max_depth_vox = std::max(img.max_depth_vox, d);
    }
  if (!(img.min_depth_vox <= img.max_depth_vox)) return {};  // no pixel centre covered
  mark_carvable(img, margin_px);
  build_pyramid(img);
  return img;
}

// Narrows [lo, hi] to the i where a + b * i lies in [min, max].
void clip_affine(double a, double b, double min, double max, int& lo, int& hi) {
  if (std::fabs(b) < 1e-12) {
    if (a < min || a > max) hi = lo - 1;
    return;
  }
  double t0 = (min - a) / b, t1 = (max - a) / b;
  if (t0 > t1) std::swap(t0, t1);
  // One voxel of slack either way: the loop re-checks every sample, the
  // clip only has to never cut a voxel that matters.
  lo = std::max(lo, static_cast<int>(std::max(-1.0, std::floor(t0) - 1)));
  hi = std::min(hi, static_cast<int>(std::min(double{kMaxDimVoxels}, std::ceil(t1) + 1)));
}

// Voxels per chunk of a line: the unit in which a line's voxels are either
// decided whole (carved or skipped) or visited one by one, and in which the
// accumulators are cleared and encoded.
constexpr int kChunkShift = 3, kChunkVoxels = 1 << kChunkShift;
// Voxels per segment: the pyramid is asked about a line's segments first,
// then about the chunks of each segment it leaves mixed.
constexpr int kSegmentVoxels = 64;

// The accumulators of one line; reused from line to line by one worker. A
// line holds, per scan, runs of voxels carved whole (carve_runs) and chunks
// visited voxel by voxel (dirty), whose sums sit in dense arrays; everything
// else is zero, so clearing and encoding cost O(runs + dirty voxels), not
// O(line length).
struct LineAccumulator {
  // One voxel's sums, in one cache line: a scan adds to several of them at
  // once. The deep part: the part of the sums from deep behind a scan's
  // surface (MergeOptions::deep_back_voxels); front: the normal sum of the
  // scans that saw the voxel in front of their surface. Where the two face
  // apart, the deep part is taken out again.
  struct alignas(64) VoxelSums {
    float weight, weighted_distance, weighted_abs_distance, nx, ny, nz;
    float deep_weight, deep_weighted_distance, deep_weighted_abs_distance, deep_nx, deep_ny, deep_nz;
    float front_nx, front_ny, front_nz;
  };
  std::vector<VoxelSums> sums;
  std::vector<std::uint8_t> carved;  // scans that carved the voxel one by one, saturating at 255
  std::vector<std::uint8_t> near;    // some carving scan's surface was within the weak distance
  // Voxel ranges [first, last] that one scan carved whole (none near its
  // surface); ranges of different scans may overlap, each counts once.
  std::vector<std::array<int, 2>> carve_runs;
  std::size_t scan_runs_begin = 0;  // where the current scan's carve_runs start
  std::vector<int> dirty;           // chunks visited voxel by voxel, in no order
  // Per chunk: kVisited if in `dirty`, | kHasSums if some voxel of it has
  // sums (else only carved and near may be nonzero there).
  static constexpr std::uint8_t kVisited = 1, kHasSums = 2;
  std::vector<std::uint8_t> chunk_flags;
  // Filled by prepare(): (voxel, +1 or -1) where a carve run starts or ends.
  std::vector<std::array<int, 2>> carve_events;

  explicit LineAccumulator(int n) : sums(n), carved(n), near(n), chunk_flags(((n - 1) >> kChunkShift) + 1) {}

  void carve(int i, bool is_near) {
    carved[i] = static_cast<std::uint8_t>(carved[i] + (carved[i] < 255));
    near[i] |= is_near;
  }
  void begin_scan() { scan_runs_begin = carve_runs.size(); }
  // The current scan carves [first, last], none of it near its surface.
  void carve_run(int first, int last) {
    if (carve_runs.size() > scan_runs_begin && carve_runs.back()[1] + 1 == first)
      carve_runs.back()[1] = last;
    else
      carve_runs.push_back({first, last});
  }
  void mark_dirty(int chunk, bool has_sums) {
    if (!chunk_flags[chunk]) dirty.push_back(chunk);
    chunk_flags[chunk] |= kVisited | (has_sums ? kHasSums : 0);
  }
  bool is_reached() const { return !dirty.empty() || !carve_runs.empty(); }

  void clear() {
    const int n = static_cast<int>(sums.size());
    for (const int chunk : dirty) {
      const int begin = chunk << kChunkShift, end = std::min(n, begin + kChunkVoxels);
      if (chunk_flags[chunk] & kHasSums) std::fill(sums.begin() + begin, sums.begin() + end, VoxelSums{});
      for (int i = begin; i < end; ++i) carved[i] = near[i] = 0;
      chunk_flags[chunk] = 0;
    }
    dirty.clear();
    carve_runs.clear();
    scan_runs_begin = 0;
  }
  // Sorts the dirty chunks and the carve runs' ends, for sweep().
  void prepare() {
    std::sort(dirty.begin(), dirty.end());
    carve_events.clear();
    for (const auto& [first, last] : carve_runs) {
      carve_events.push_back({first, 1});
      carve_events.push_back({last + 1, -1});
    }
    std::sort(carve_events.begin(), carve_events.end());
  }
  // Walks the line's n voxels in order after prepare(), appending to `runs`
  // constant(carving scans) for each stretch outside the dirty chunks and
  // voxel(i, carving scans, whether its chunk has sums) for each voxel in
  // them.
  template <class Constant, class Voxel>
  void sweep(int n, std::vector<volume::EncodedLine::Run>& runs, Constant constant, Voxel voxel) const {
    runs.clear();
    // Joins constant EMPTY or UNSEEN runs (EncodedLine::encode would join
    // them too, and equal SEEN voxels as well).
    auto push = [&](const volume::Element& e, int count) {
      if (!runs.empty() && e.state != volume::State::kSeen && runs.back().element.state == e.state)
        runs.back().count += static_cast<std::uint32_t>(count);
      else
        runs.push_back({e, static_cast<std::uint32_t>(count)});
    };
    std::size_t event = 0, next_dirty = 0;
    int carving = 0;
    auto advance_to = [&](int x) {
      for (; event < carve_events.size() && carve_events[event][0] <= x; ++event) carving += carve_events[event][1];
    };
    for (int x = 0; x < n;) {
      advance_to(x);
      const int dirty_at = next_dirty < dirty.size() ? dirty[next_dirty] << kChunkShift : n;
      if (dirty_at == x) {
        const bool has_sums = (chunk_flags[x >> kChunkShift] & kHasSums) != 0;
        for (const int end = std::min(n, x + kChunkVoxels); x < end; ++x) {
          advance_to(x);
          push(voxel(x, carved[x] + carving, has_sums), 1);
        }
        ++next_dirty;
        continue;
      }
      const int event_at = event < carve_events.size() ? carve_events[event][0] : n;
      const int stop = std::min({event_at, dirty_at, n});
      push(constant(carving), stop - x);
      x = stop;
    }
  }

  // Whether voxel i's deep-back part goes: it is the back of a surface that
  // faces away from the surface the voxel lies in front of (the other side
  // of a thin wall), not a misregistered scan of the same side.
  bool drops_deep(int i) const {
    const VoxelSums& s = sums[i];
    return s.deep_weight > 0 && s.front_nx * s.deep_nx + s.front_ny * s.deep_ny + s.front_nz * s.deep_nz < 0;
  }
  // The sums of voxel i, without its deep-back part where that goes.
  struct Sums {
    float weight, weighted_distance, weighted_abs_distance;
    Vec3f normal;
  };
  Sums kept(int i) const {
    const VoxelSums& s = sums[i];
    if (!drops_deep(i)) return {s.weight, s.weighted_distance, s.weighted_abs_distance, {s.nx, s.ny, s.nz}};
    return {s.weight - s.deep_weight,
            s.weighted_distance - s.deep_weighted_distance,
            s.weighted_abs_distance - s.deep_weighted_abs_distance,
            {s.nx - s.deep_nx, s.ny - s.deep_ny, s.nz - s.deep_nz}};
  }
};

// A line's affine map to one image in float, as the voxel loop steps it:
// (fu, fv, z) = (au + bu i, av + bv i, az + bz i).
struct LineMap {
  float au, bu, av, bv, az, bz;
};

// Up to 8 voxels of a chunk, sorted by the voxel loop's first tests: those
// that carve whatever the bilinear depth (farther in front of the nearest
// pixel's depth than `far`; `nearest` holds that pixel), and those that
// need the whole loop (neither that far in front nor behind). The rest, off
// the image or its window, without a surface or far behind, add nothing.
// The arithmetic is the voxel loop's, lane by lane, in the same order and
// roundings (no fused multiply-add), so each voxel is sorted as the loop
// would sort it.
struct ChunkTriage {
  unsigned carve = 0, whole = 0;  // bit l: voxel first + l
  alignas(32) std::array<std::int32_t, 8> nearest{};
};

#if defined(__x86_64__) && defined(__GNUC__)
#define HOLEFILL_MERGE_AVX2 1

bool has_avx2() {
  static const bool yes = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return yes;
}

[[gnu::target("avx2")]] ChunkTriage triage_chunk(const DepthImage& img, const LineMap& map, float far, int first,
                                                 int count) {
  static_assert(sizeof(DepthImage::Sample) == 8 && offsetof(DepthImage::Sample, depth_vox) == 0);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256 fi = _mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_set1_epi32(first), lane));
  const __m256 fu = _mm256_add_ps(_mm256_set1_ps(map.au), _mm256_mul_ps(_mm256_set1_ps(map.bu), fi));
  const __m256 fv = _mm256_add_ps(_mm256_set1_ps(map.av), _mm256_mul_ps(_mm256_set1_ps(map.bv), fi));
  const __m256 zero = _mm256_setzero_ps();
  __m256i ok =
      _mm256_castps_si256(_mm256_and_ps(_mm256_cmp_ps(fu, zero, _CMP_GE_OQ), _mm256_cmp_ps(fv, zero, _CMP_GE_OQ)));
  ok = _mm256_and_si256(ok, _mm256_cmpgt_epi32(_mm256_set1_epi32(count), lane));
  const __m256i c0 = _mm256_cvttps_epi32(fu), r0 = _mm256_cvttps_epi32(fv);
  const __m256 tu = _mm256_sub_ps(fu, _mm256_cvtepi32_ps(c0)), tv = _mm256_sub_ps(fv, _mm256_cvtepi32_ps(r0));
  const __m256i wc = _mm256_sub_epi32(c0, _mm256_set1_epi32(img.col0));
  const __m256i wr = _mm256_sub_epi32(r0, _mm256_set1_epi32(img.row0));
  const __m256i izero = _mm256_setzero_si256();
  __m256i out = _mm256_or_si256(_mm256_cmpgt_epi32(c0, _mm256_set1_epi32(img.full_width - 2)),
                                _mm256_cmpgt_epi32(r0, _mm256_set1_epi32(img.full_height - 2)));
  out = _mm256_or_si256(out, _mm256_or_si256(_mm256_cmpgt_epi32(izero, wc), _mm256_cmpgt_epi32(izero, wr)));
  out = _mm256_or_si256(out, _mm256_or_si256(_mm256_cmpgt_epi32(wc, _mm256_set1_epi32(img.width - 2)),
                                             _mm256_cmpgt_epi32(wr, _mm256_set1_epi32(img.height - 2))));
  ok = _mm256_andnot_si256(out, ok);
  const __m256i w = _mm256_set1_epi32(img.width);
  const __m256i half = _mm256_castps_si256(_mm256_set1_ps(0.5f));
  const __m256i right = _mm256_and_si256(_mm256_castps_si256(_mm256_cmp_ps(tu, _mm256_castsi256_ps(half), _CMP_GE_OQ)),
                                         _mm256_set1_epi32(1));
  const __m256i down =
      _mm256_and_si256(_mm256_castps_si256(_mm256_cmp_ps(tv, _mm256_castsi256_ps(half), _CMP_GE_OQ)), w);
  const __m256i nearest =
      _mm256_add_epi32(_mm256_add_epi32(_mm256_mullo_epi32(wr, w), wc), _mm256_add_epi32(right, down));
  const __m256 no_surface = _mm256_set1_ps(kNoSurface);
  const __m256 depth = _mm256_mask_i32gather_ps(no_surface, reinterpret_cast<const float*>(img.samples.data()),
                                                _mm256_and_si256(nearest, ok), _mm256_castsi256_ps(ok), 8);
  const __m256 surface = _mm256_and_ps(_mm256_castsi256_ps(ok), _mm256_cmp_ps(depth, no_surface, _CMP_NEQ_UQ));
  const __m256 z = _mm256_add_ps(_mm256_set1_ps(map.az), _mm256_mul_ps(_mm256_set1_ps(map.bz), fi));
  const __m256 d = _mm256_sub_ps(z, depth);
  const __m256 carve = _mm256_and_ps(surface, _mm256_cmp_ps(d, _mm256_set1_ps(far), _CMP_GT_OQ));
  const __m256 behind = _mm256_cmp_ps(d, _mm256_set1_ps(-far), _CMP_LT_OQ);
  const __m256 whole = _mm256_andnot_ps(_mm256_or_ps(carve, behind), surface);
  ChunkTriage t;
  _mm256_store_si256(reinterpret_cast<__m256i*>(t.nearest.data()), nearest);
  t.carve = static_cast<unsigned>(_mm256_movemask_ps(carve));
  t.whole = static_cast<unsigned>(_mm256_movemask_ps(whole));
  return t;
}
#endif

// The most blocks a run's test reads: it takes the finest level of the
// pyramid where the run's pixels span no more.
constexpr int kMaxBlocksRead = 9;
// The same for a brick of voxels (bricks are fewer, and wider).
constexpr int kMaxBrickBlocksRead = 16;

// The bounds of the pyramid's blocks under every pixel that a voxel can
// take as nearest when its image position lies in [u_lo, u_hi] x [v_lo,
// v_hi] (that box with a pixel of slack, so that the rounding of the
// per-voxel arithmetic cannot leave it), at the finest level where that box
// spans at most max_blocks blocks; none unless every such voxel's bilinear
// cell lies inside the image, as the voxel loop requires (or it skips some
// of them for another reason).
template <class T>
std::optional<DepthImage::Block> blocks_in(const DepthImage& img, T u_lo, T u_hi, T v_lo, T v_hi, int max_blocks) {
  if (!(u_lo >= T(0.01) && v_lo >= T(0.01) && u_hi < img.full_width - T(1.01) && v_hi < img.full_height - T(1.01)))
    return {};
  // In the window's pixels (the voxels of the region read none beyond it).
  const int c_lo = std::max(0, static_cast<int>(u_lo) - 1 - img.col0),
            c_hi = std::min(img.width - 1, static_cast<int>(u_hi) + 2 - img.col0);
  const int r_lo = std::max(0, static_cast<int>(v_lo) - 1 - img.row0),
            r_hi = std::min(img.height - 1, static_cast<int>(v_hi) + 2 - img.row0);
  if (c_lo > c_hi || r_lo > r_hi) return {};
  std::size_t level = 0;
  int shift = DepthImage::kFinestBlockShift;
  while (level + 1 < img.pyramid.size() &&
         ((c_hi >> shift) - (c_lo >> shift) + 1) * ((r_hi >> shift) - (r_lo >> shift) + 1) > max_blocks) {
    ++level;
    ++shift;
  }
  const DepthImage::Level& blocks = img.pyramid[level];
  DepthImage::Block under;
  for (int by = r_lo >> shift; by <= r_hi >> shift; ++by)
    for (int bx = c_lo >> shift; bx <= c_hi >> shift; ++bx)
      under.add(blocks.blocks[std::size_t(by) * blocks.blocks_x + bx]);
  return under;
}

// blocks_in for the voxels [i0, i1] of a line, at the positions the voxel
// loop computes for its ends.
std::optional<DepthImage::Block> blocks_under(const DepthImage& img, const LineMap& m, int i0, int i1) {
  const float f0 = static_cast<float>(i0), f1 = static_cast<float>(i1);
  const float u0 = m.au + m.bu * f0, u1 = m.au + m.bu * f1;
  const float v0 = m.av + m.bv * f0, v1 = m.av + m.bv * f1;
  return blocks_in(img, std::min(u0, u1), std::max(u0, u1), std::min(v0, v1), std::max(v0, v1), kMaxBlocksRead);
}

// A brick of voxels against one scan, decided from the pyramid before its
// lines are walked: every voxel of it carved, every voxel skipped, or
// neither (its lines go on as if no brick had been tested).
enum class Brick : std::uint8_t { kMixed, kCarve, kSkip };
// Bricks are kBrickVoxels on a side: a tile of kBrickVoxels^2 lines is
// tested brick by brick along x, in chunks (kChunkVoxels divides it).
constexpr int kBrickShift = 3, kBrickVoxels = 1 << kBrickShift;
static_assert(kBrickVoxels % kChunkVoxels == 0);

class Merger {
 public:
  // Merges the voxels [x_first, x_last] of the lines it is asked for.
  Merger(const std::vector<DepthImage>& images, Dims dims, int x_first, int x_last, const MergeOptions& opts)
      : images_(images),
        dims_(dims),
        x_first_(x_first),
        x_last_(x_last),
        ramp_(opts.ramp_voxels),
        weak_(opts.weak_carve_voxels),
        deep_back_(opts.deep_back_voxels),
        disagreement_(opts.disagreement_ratio),
        carve_(opts.carve),
        taper_(opts.taper_back),
        skip_far_runs_(opts.skip_far_runs) {}

  // Bricks per line: the size of one scan's part of decide_bricks' states.
  int bricks_per_line() const { return ((dims_.x - 1) >> kBrickShift) + 1; }

  // The bricks of the tile of lines [j0, j1] x [k0, k1] (at most
  // kBrickVoxels each way), scan by scan: states[s * bricks_per_line() + b]
  // for scan s and the brick of voxels [b, b + 1) * kBrickVoxels along x.
  // A brick is carved (or skipped) whole where the pyramid's bounds under
  // its image decide it as the voxel loop would each of its voxels; its
  // image and depths come from the exact affine map, widened by the most
  // that the voxel loop's float arithmetic can stray from it.
  void decide_bricks(int j0, int j1, int k0, int k1, std::vector<Brick>& states) const {
    const int per_line = bricks_per_line();
    states.assign(images_.size() * static_cast<std::size_t>(per_line), Brick::kMixed);
    if (!skip_far_runs_) return;
    const float far = ramp_ + kMaxBilinearSpreadVoxels;
    for (std::size_t s = 0; s < images_.size(); ++s) {
      const DepthImage& img = images_[s];
      if (img.is_empty()) continue;
      const auto& m = img.to_image;
      // Each row of the map over the tile's (j, k), then over x per brick.
      std::array<double, 3> lo{}, hi{};
      double z_reach = std::fabs(m[2][3]) + std::fabs(m[2][1]) * std::max(std::abs(j0), std::abs(j1)) +
                       std::fabs(m[2][2]) * std::max(std::abs(k0), std::abs(k1));
      for (int r = 0; r < 3; ++r) {
        lo[r] = m[r][3] + std::min(m[r][1] * j0, m[r][1] * j1) + std::min(m[r][2] * k0, m[r][2] * k1);
        hi[r] = m[r][3] + std::max(m[r][1] * j0, m[r][1] * j1) + std::max(m[r][2] * k0, m[r][2] * k1);
      }
      for (int b = x_first_ >> kBrickShift; b <= x_last_ >> kBrickShift; ++b) {
        const int x0 = b << kBrickShift, x1 = std::min(dims_.x - 1, x0 + kBrickVoxels - 1);
        std::array<double, 3> a{}, c{};
        for (int r = 0; r < 3; ++r) {
          a[r] = lo[r] + std::min(m[r][0] * x0, m[r][0] * x1);
          c[r] = hi[r] + std::max(m[r][0] * x0, m[r][0] * x1);
        }
        const std::optional<DepthImage::Block> under = blocks_in(img, a[0], c[0], a[1], c[1], kMaxBrickBlocksRead);
        if (!under) continue;
        // The voxel loop's z = float(az) + float(bz) * i, each step rounded:
        // within a few float epsilons of |az| + |bz i| of the exact value.
        const double slack = 1e-3 + 8.0 * std::numeric_limits<float>::epsilon() * (z_reach + std::fabs(m[2][0]) * x1);
        Brick& state = states[s * static_cast<std::size_t>(per_line) + static_cast<std::size_t>(b)];
        if (a[2] > double{under->carve_depth} + far + 2 * slack)
          state = Brick::kCarve;
        else if (c[2] < double{under->min_depth} - far - 2 * slack)
          state = Brick::kSkip;
      }
    }
  }

  // Accumulates every scan along line (j, k), with the states of its tile's
  // bricks (decide_bricks); returns false when no scan reached it (the line
  // stays UNSEEN).
  bool accumulate(int j, int k, std::span<const Brick> bricks, LineAccumulator& acc) const {
    acc.clear();
    const auto per_line = static_cast<std::size_t>(bricks_per_line());
    for (std::size_t s = 0; s < images_.size(); ++s)
      if (!images_[s].is_empty()) accumulate_scan(images_[s], j, k, bricks.subspan(s * per_line, per_line), acc);
    acc.prepare();
    return acc.is_reached();
  }

  // The merged line, as runs. SEEN where the kept weight is positive, else
  // EMPTY where some scan carved, else UNSEEN.
  void encode(const LineAccumulator& acc, std::vector<volume::EncodedLine::Run>& runs) const {
    acc.sweep(
        dims_.x, runs, [](int carving) { return carving ? volume::Element::empty() : volume::Element::unseen(); },
        [&](int i, int carving, bool has_sums) {
          if (has_sums)
            if (const LineAccumulator::Sums s = acc.kept(i); s.weight > 0)
              return volume::Element::seen(s.weighted_distance / s.weight, std::max(s.weight, kMinStoredWeight),
                                           s.normal);
          return carving ? volume::Element::empty() : volume::Element::unseen();
        });
  }

  // The weak-evidence line of MergeResult as runs; false if it has no weak
  // voxel (only voxels of dirty chunks can be weak).
  bool encode_weak(const LineAccumulator& acc, std::vector<volume::EncodedLine::Run>& runs) const {
    bool any = false;
    acc.sweep(
        dims_.x, runs, [](int) { return volume::Element::empty(); },
        [&](int i, int carving, bool has_sums) {
          const LineAccumulator::Sums s = has_sums ? acc.kept(i) : LineAccumulator::Sums{0, 0, 0, {}};
          const bool weak = s.weight > 0 ? std::fabs(s.weighted_distance) < disagreement_ * s.weighted_abs_distance
                                         : carving == 1 && acc.near[i];
          any = any || weak;
          return weak ? volume::Element::unseen() : volume::Element::empty();
        });
    return any;
  }

  // The reference's encodings (skip_far_runs = false, where no carve runs
  // exist): every voxel of the line from its dense sums, as write_line
  // takes it. encode_dense_weak is false if the line has no weak voxel.
  void encode_dense(const LineAccumulator& acc, std::span<volume::Element> out) const {
    for (int i = 0; i < dims_.x; ++i) {
      const LineAccumulator::Sums s = acc.kept(i);
      if (s.weight > 0)
        out[i] = volume::Element::seen(s.weighted_distance / s.weight, std::max(s.weight, kMinStoredWeight), s.normal);
      else
        out[i] = acc.carved[i] ? volume::Element::empty() : volume::Element::unseen();
    }
  }
  bool encode_dense_weak(const LineAccumulator& acc, std::span<volume::Element> out) const {
    bool any = false;
    for (int i = 0; i < dims_.x; ++i) {
      const LineAccumulator::Sums s = acc.kept(i);
      const bool weak = s.weight > 0 ? std::fabs(s.weighted_distance) < disagreement_ * s.weighted_abs_distance
                                     : acc.carved[i] == 1 && acc.near[i];
      out[i] = weak ? volume::Element::unseen() : volume::Element::empty();
      any = any || weak;
    }
    return any;
  }

 private:
  // One scan's constants along one line, for the voxel loop.
  struct ScanLine {
    const DepthImage& img;
    LineMap map;
    float far;  // beyond this distance from the nearest pixel's depth, no bilinear depth reaches the ramp
    float sx, sy, sz;
    // A thousandth of a voxel, or more for depths so large that float's
    // steps approach it: how far a voxel's z, as the voxel loop computes
    // it, may stray from the range of the z of a segment's ends.
    float slack;
  };

  void accumulate_scan(const DepthImage& img, int j, int k, std::span<const Brick> bricks, LineAccumulator& acc) const {
    const auto& m = img.to_image;
    const double au = m[0][1] * j + m[0][2] * k + m[0][3], bu = m[0][0];
    const double av = m[1][1] * j + m[1][2] * k + m[1][3], bv = m[1][0];
    const double az = m[2][1] * j + m[2][2] * k + m[2][3], bz = m[2][0];
    int lo = x_first_, hi = x_last_;
    clip_affine(au, bu, img.col0, img.col0 + img.width - 1.0, lo, hi);
    clip_affine(av, bv, img.row0, img.row0 + img.height - 1.0, lo, hi);
    const double z_max = carve_ ? std::numeric_limits<double>::max() : img.max_depth_vox + ramp_ + 1.0;
    clip_affine(az, bz, img.min_depth_vox - ramp_ - 1.0, z_max, lo, hi);
    if (lo > hi) return;

    // The line of sight (unit, world = voxel axes) over the normals' scale:
    // depth times |view . normal_q| is the depth along the surface normal.
    // Beyond `far` from the nearest pixel's depth the bilinear depth cannot
    // bring a voxel into the ramp: it lies within the spread of the four
    // pixels, which the nearest is one of.
    const ScanLine line{img,
                        {static_cast<float>(au), static_cast<float>(bu), static_cast<float>(av), static_cast<float>(bv),
                         static_cast<float>(az), static_cast<float>(bz)},
                        ramp_ + kMaxBilinearSpreadVoxels,
                        static_cast<float>(m[2][0]) / 127.0f,
                        static_cast<float>(m[2][1]) / 127.0f,
                        static_cast<float>(m[2][2]) / 127.0f,
                        1e-3f + 4.0f * std::numeric_limits<float>::epsilon() *
                                    static_cast<float>(std::max(std::fabs(az + bz * lo), std::fabs(az + bz * hi)))};
    acc.begin_scan();
    if (!skip_far_runs_) {
      walk_voxels(line, lo, hi, acc);
      return;
    }
    // The pyramid decides only where a segment's every bilinear cell lies
    // inside the image; u and v are monotone along the line (float rounding
    // is), so those voxels form one range, and the few at its ends (the clip
    // keeps a voxel of slack) go one by one.
    auto is_inside = [&](int i) {
      const float u = line.map.au + line.map.bu * static_cast<float>(i);
      const float v = line.map.av + line.map.bv * static_cast<float>(i);
      return u >= 0.01f && v >= 0.01f && u < img.full_width - 1.01f && v < img.full_height - 1.01f;
    };
    int inner_lo = lo, inner_hi = hi;
    while (inner_lo <= inner_hi && !is_inside(inner_lo)) ++inner_lo;
    while (inner_hi >= inner_lo && !is_inside(inner_hi)) --inner_hi;
    walk_voxels(line, lo, std::min(hi, inner_lo - 1), acc);
    if (inner_lo > inner_hi) return;
    // Segments of kSegmentVoxels, then the chunks of each segment the
    // pyramid leaves mixed, then the voxels of each chunk it leaves mixed.
    // (Measured on the bunny: a third level, or halving instead, reads more
    // blocks than it saves voxels.)
    // A chunk in a brick decided whole takes the brick's state.
    auto brick_decides = [&](int chunk_lo, int chunk_hi) {
      switch (bricks[static_cast<std::size_t>(chunk_lo >> kBrickShift)]) {
        case Brick::kMixed: return false;
        case Brick::kCarve:
          if (carve_) acc.carve_run(chunk_lo, chunk_hi);
          return true;
        case Brick::kSkip: return true;
      }
      return false;
    };
    for (int seg_lo = inner_lo; seg_lo <= inner_hi;) {
      const int seg_hi = std::min(inner_hi, (seg_lo | (kSegmentVoxels - 1)));
      bool mixed_brick = false;
      for (int b = seg_lo >> kBrickShift; b <= seg_hi >> kBrickShift; ++b)
        mixed_brick = mixed_brick || bricks[static_cast<std::size_t>(b)] == Brick::kMixed;
      if (!mixed_brick || !decide(line, seg_lo, seg_hi, acc))
        for (int chunk_lo = seg_lo; chunk_lo <= seg_hi;) {
          const int chunk_hi = std::min(seg_hi, chunk_lo | (kChunkVoxels - 1));
          if (!brick_decides(chunk_lo, chunk_hi) && !decide(line, chunk_lo, chunk_hi, acc))
            voxel_loop(line, chunk_lo, chunk_hi, acc);
          chunk_lo = chunk_hi + 1;
        }
      seg_lo = seg_hi + 1;
    }
    walk_voxels(line, inner_hi + 1, hi, acc);
  }

  // Voxels [first, last] one by one, a chunk at a time.
  void walk_voxels(const ScanLine& line, int first, int last, LineAccumulator& acc) const {
    while (first <= last) {
      const int chunk_hi = std::min(last, first | (kChunkVoxels - 1));
      voxel_loop(line, first, chunk_hi, acc);
      first = chunk_hi + 1;
    }
  }

  // Carves [first, last] whole (if carving) or skips it, and returns true,
  // where the pyramid's bounds under it decide it as the voxel loop would:
  // every voxel more than `far` (with the slack) in front of every pixel
  // under the segment, all of which may carve, or behind every surface
  // pixel under it (each voxel's z lies within the slack of the range of
  // its ends' z). False where they do not (a mixed segment).
  bool decide(const ScanLine& line, int first, int last, LineAccumulator& acc) const {
    const std::optional<DepthImage::Block> under = blocks_under(line.img, line.map, first, last);
    if (!under) return false;
    const float z0 = line.map.az + line.map.bz * static_cast<float>(first);
    const float z1 = line.map.az + line.map.bz * static_cast<float>(last);
    if (std::min(z0, z1) > under->carve_depth + line.far + 2 * line.slack) {
      if (carve_) acc.carve_run(first, last);
      return true;
    }
    return std::max(z0, z1) < under->min_depth - line.far - 2 * line.slack;
  }

  // Voxels [first, last] (within one chunk) against one scan, one by one:
  // the reference that the pyramid's decisions must reproduce. With AVX2,
  // the chunk's voxels are first sorted 8 at a time by the loop's first
  // tests (triage_chunk), and only those that need more go through it.
  void voxel_loop(const ScanLine& line, int first, int last, LineAccumulator& acc) const {
    bool has_sums = false;
#ifdef HOLEFILL_MERGE_AVX2
    // The lanes index pixels in 32 bits.
    if (has_avx2() && line.img.samples.size() <= static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()) &&
        detail::vector_voxel_loop.load(std::memory_order_relaxed)) {
      const ChunkTriage t = triage_chunk(line.img, line.map, line.far, first, last - first + 1);
      if (carve_)
        for (unsigned m = t.carve; m != 0; m &= m - 1) {
          const int l = std::countr_zero(m);
          if (line.img.normal_q[static_cast<std::size_t>(t.nearest[static_cast<std::size_t>(l)])][3])
            acc.carve(first + l, false);
        }
      for (unsigned m = t.whole; m != 0; m &= m - 1) has_sums |= voxel(line, first + std::countr_zero(m), acc);
      acc.mark_dirty(first >> kChunkShift, has_sums);
      return;
    }
#endif
    for (int i = first; i <= last; ++i) has_sums |= voxel(line, i, acc);
    acc.mark_dirty(first >> kChunkShift, has_sums);
  }

  // Voxel i against one scan; true if it added to the voxel's sums.
  [[gnu::always_inline]] bool voxel(const ScanLine& line, int i, LineAccumulator& acc) const {
    const DepthImage& img = line.img;
    const int w = img.width;
    const float fau = line.map.au, fbu = line.map.bu, fav = line.map.av, fbv = line.map.bv, faz = line.map.az,
                fbz = line.map.bz;
    const float ramp = ramp_;
    const float taper_start = -0.5f * ramp, inv_taper_len = 2.0f / ramp;
    const float deep_back = deep_back_;
    const float sx = line.sx, sy = line.sy, sz = line.sz;
    const float far = line.far;
    const DepthImage::Sample* px = img.samples.data();
    const float fi = static_cast<float>(i);
    const float fu = fau + fbu * fi, fv = fav + fbv * fi;
    if (!(fu >= 0.0f && fv >= 0.0f)) return false;
    const int c0 = static_cast<int>(fu), r0 = static_cast<int>(fv);
    if (c0 > img.full_width - 2 || r0 > img.full_height - 2) return false;
    const float tu = fu - c0, tv = fv - r0;
    // The window holds the cell of every voxel of the region.
    const int wc = c0 - img.col0, wr = r0 - img.row0;
    if (wc < 0 || wr < 0 || wc > w - 2 || wr > img.height - 2) return false;
    const std::size_t p00 = std::size_t(wr) * w + wc;
    const std::size_t nearest = p00 + (tu >= 0.5f ? 1 : 0) + (tv >= 0.5f ? w : 0);
    const float d_nearest = px[nearest].depth_vox;
    if (d_nearest == kNoSurface) return false;  // then bilinear is out too
    const float z = faz + fbz * fi;
    if (z - d_nearest > far) {
      if (carve_ && img.normal_q[nearest][3]) acc.carve(i, false);  // farther than the weak distance can reach
      return false;
    }
    if (z - d_nearest < -far) return false;
    const float d00 = px[p00].depth_vox, d10 = px[p00 + 1].depth_vox, d01 = px[p00 + w].depth_vox,
                d11 = px[p00 + w + 1].depth_vox;
    float surface, c;
    const float d_lo = std::min(std::min(d00, d10), std::min(d01, d11));
    const float d_hi = std::max(std::max(d00, d10), std::max(d01, d11));
    if (d_lo != kNoSurface && d_hi - d_lo <= kMaxBilinearSpreadVoxels) {
      const float w00 = (1 - tu) * (1 - tv), w10 = tu * (1 - tv), w01 = (1 - tu) * tv, w11 = tu * tv;
      surface = w00 * d00 + w10 * d10 + w01 * d01 + w11 * d11;
      c = w00 * px[p00].confidence + w10 * px[p00 + 1].confidence + w01 * px[p00 + w].confidence +
          w11 * px[p00 + w + 1].confidence;
    } else {
      // The nearest pixel gives everything where bilinear interpolation
      // does not apply (and the normal always).
      surface = d_nearest;
      c = px[nearest].confidence;
    }
    const float d = z - surface;
    if (d > ramp) {
      if (carve_ && img.normal_q[nearest][3]) acc.carve(i, d <= ramp + weak_);
      return false;
    }
    if (!(d > -ramp)) return false;
    float weight = c;
    if (taper_ && d < taper_start) weight *= (d + ramp) * inv_taper_len;
    if (!(weight > 0)) return false;
    const auto& n = img.normal_q[nearest];
    LineAccumulator::VoxelSums& s = acc.sums[i];
    s.weight += weight;
    s.weighted_distance += weight * d;
    s.weighted_abs_distance += weight * std::fabs(d);
    const float wn = weight / volume::kNormalUnits;
    s.nx += wn * n[0];
    s.ny += wn * n[1];
    s.nz += wn * n[2];
    if (deep_back > 0) {
      if (d > 0) {
        s.front_nx += wn * n[0];
        s.front_ny += wn * n[1];
        s.front_nz += wn * n[2];
      } else if (d * std::fabs(sx * n[0] + sy * n[1] + sz * n[2]) < -deep_back) {
        s.deep_weight += weight;
        s.deep_weighted_distance += weight * d;
        s.deep_weighted_abs_distance += weight * std::fabs(d);
        s.deep_nx += wn * n[0];
        s.deep_ny += wn * n[1];
        s.deep_nz += wn * n[2];
      }
    }
    return true;
  }

  const std::vector<DepthImage>& images_;
  Dims dims_;
  int x_first_, x_last_;
  float ramp_;
  float weak_;
  float deep_back_;
  float disagreement_;
  bool carve_;
  bool taper_;
  bool skip_far_runs_;
};

// Bytes a SEEN voxel takes in a line's encoding (7-byte body, and headers).
constexpr std::uint64_t kSeenVoxelBytes = 8;

// What the estimate and scans_reaching need of one scan, whatever the box:
// its image frame and map, the depths of its surface (voxels), and, for
// the estimate, its vertices in world.
struct ScanFootprint {
  ImageFrame frame;
  std::array<std::array<double, 4>, 3> map{};
  int margin_px = 0;
  float depth_lo = std::numeric_limits<float>::infinity(), depth_hi = -std::numeric_limits<float>::infinity();
  float spacing_m = 0;
  std::vector<Vec3f> world;
};

std::vector<ScanFootprint> footprints(std::span<const scan::AlignedScan> scans, const MergeOptions& opts,
                                      const Grid& grid, bool with_points) {
  std::vector<ScanFootprint> out(scans.size());
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const scan::AlignedScan& s = scans[i];
    ScanFootprint& f = out[i];
    f.spacing_m = s.mesh.grid_spacing_m;
    f.frame = image_frame(s, opts.voxel_size_m);
    if (with_points) {
      f.world.reserve(s.mesh.mesh.positions.size());
      for (const Vec3f& p : s.mesh.mesh.positions) f.world.push_back(s.to_world.to_world(p));
    }
    if (f.frame.width == 0) continue;
    f.map = image_map(s, f.frame, grid, opts.voxel_size_m);
    f.margin_px = carve_margin_pixels(opts.carve_margin_voxels, opts.voxel_size_m, f.frame);
    for (const auto& tri : s.mesh.mesh.triangles)
      for (std::uint32_t v : tri) {
        const float depth = static_cast<float>(s.mesh.mesh.positions[v].z / opts.voxel_size_m);
        f.depth_lo = std::min(f.depth_lo, depth);
        f.depth_hi = std::max(f.depth_hi, depth);
      }
  }
  return out;
}

// Whether the scan can change a voxel of `box`: the box maps into its image
// (image_window) and no deeper than its nearest surface less the ramp and
// the bilinear spread (nor, without carving, beyond its farthest surface
// plus those).
bool reaches(const ScanFootprint& f, Box box, const MergeOptions& opts) {
  if (f.frame.width == 0 || image_window(f.map, f.frame, box, f.margin_px)[2] == 0) return false;
  const double reach = opts.ramp_voxels + kMaxBilinearSpreadVoxels + 2;
  const std::array<double, 2> depth = map_range(f.map, box)[2];
  return !(depth[1] < f.depth_lo - reach || (!opts.carve && depth[0] > f.depth_hi + reach));
}

// The scans (indices into `prints`) that reach `box`.
std::vector<std::size_t> reaching(std::span<const ScanFootprint> prints, Box box, const MergeOptions& opts) {
  std::vector<std::size_t> out;
  for (std::size_t s = 0; s < prints.size(); ++s)
    if (reaches(prints[s], box, opts)) out.push_back(s);
  return out;
}

// The merge's estimate for `region` from the scans `used` (indices into
// `scans`).
MergeEstimate estimate_region(std::span<const ScanFootprint> scans, std::span<const std::size_t> used,
                              const MergeOptions& opts, const Grid& grid, Box region, bool with_evidence) {
  MergeEstimate e;
  e.dims = {region.x1 - region.x0 + 1, region.y1 - region.y0 + 1, region.z1 - region.z0 + 1};
  e.index_bytes = volume_bytes(e.dims, 0, with_evidence);
  double spacing = 0;
  for (const std::size_t i : used) {
    const ScanFootprint& f = scans[i];
    spacing = std::max(spacing, double{f.spacing_m});
    if (f.frame.width == 0) continue;
    // The window of the image the region reads (render_depth_image's).
    const auto [col0, row0, width, height] = image_window(f.map, f.frame, region, f.margin_px);
    if (width == 0) continue;
    e.image_bytes += std::uint64_t(width) * std::uint64_t(height) *
                     (sizeof(DepthImage::Sample) + sizeof(std::array<std::int8_t, 4>));
    for (const auto& [bx, by] : pyramid_shape(width, height))
      e.image_bytes += std::uint64_t(bx) * std::uint64_t(by) * sizeof(DepthImage::Block);
  }
  // The scanned area, from the cells the points fall in: a surface of area
  // A crosses about 1.5 A / h^2 cells of side h (the mean of |nx|+|ny|+|nz|
  // over directions), as long as h exceeds the point spacing.
  const double h = std::max(4.0 * opts.voxel_size_m, 2.0 * spacing);
  // Only the points within the ramp of the region count.
  std::array<double, 3> box_lo{}, box_hi{};
  const std::array<int, 3> first{region.x0, region.y0, region.z0}, last{region.x1, region.y1, region.z1};
  for (int a = 0; a < 3; ++a) {
    box_lo[a] = grid.origin_m[a] + (first[a] - opts.ramp_voxels - 1) * opts.voxel_size_m;
    box_hi[a] = grid.origin_m[a] + (last[a] + opts.ramp_voxels + 1) * opts.voxel_size_m;
  }
  std::vector<std::uint64_t> cells;
  for (const std::size_t i : used)
    for (const Vec3f& w : scans[i].world) {
      if (w.x < box_lo[0] || w.y < box_lo[1] || w.z < box_lo[2] || w.x > box_hi[0] || w.y > box_hi[1] ||
          w.z > box_hi[2])
        continue;
      std::uint64_t key = 0;
      for (int a = 0; a < 3; ++a)
        key = key * 2097152u +
              static_cast<std::uint64_t>(std::floor((w[a] - grid.origin_m[a]) / h) + 1048576.0) % 2097152u;
      cells.push_back(key);
    }
  std::sort(cells.begin(), cells.end());
  const auto occupied = static_cast<double>(std::unique(cells.begin(), cells.end()) - cells.begin());
  const double area_m2 = occupied * h * h / 1.5;
  // The SEEN band is the ramp on both sides of the surface, measured along
  // the lines of sight, which meet the surface obliquely: about 2 ramps
  // thick on average.
  const double seen = area_m2 / (opts.voxel_size_m * opts.voxel_size_m) * 2.0 * opts.ramp_voxels;
  e.seen_voxels = static_cast<std::uint64_t>(std::min(seen, static_cast<double>(e.dims.count())));
  e.bytes = e.image_bytes + volume_bytes(e.dims, e.seen_voxels, with_evidence);
  return e;
}

MergeEstimate estimate(std::span<const scan::AlignedScan> scans, const MergeOptions& opts, const Grid& grid,
                       bool with_evidence) {
  std::vector<std::size_t> all(scans.size());
  std::iota(all.begin(), all.end(), std::size_t{0});
  return estimate_region(footprints(scans, opts, grid, true), all, opts, grid, region_of(grid, opts), with_evidence);
}

MergeResult merge(std::span<const scan::AlignedScan> scans, const MergeOptions& opts, bool with_evidence) {
  validate_options(opts);
  for (std::size_t s = 0; s < scans.size(); ++s) validate_scan(scans[s], s);
  const Grid grid = make_grid(scans, opts);
  const Box region = region_of(grid, opts);
  if (opts.max_memory_bytes != 0) {
    const MergeEstimate e = estimate(scans, opts, grid, with_evidence);
    check_memory(e.bytes, opts.max_memory_bytes, "merge",
                 "a " + std::to_string(e.dims.x) + " x " + std::to_string(e.dims.y) + " x " + std::to_string(e.dims.z) +
                     " grid; depth images " + format_bytes(e.image_bytes) + ", line index " +
                     format_bytes(e.index_bytes) + ", about " + std::to_string(e.seen_voxels) + " SEEN voxels");
  }
  if (opts.progress) opts.progress("merge", 0.0);

  tbb::task_arena arena(arena_threads(opts.threads));
  std::vector<DepthImage> images(scans.size());
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, scans.size(), [&](std::size_t s) {
      images[s] = render_depth_image(scans[s], grid, region, opts.voxel_size_m, opts.carve_margin_voxels);
    });
  });
  if (opts.images_rendered) opts.images_rendered();  // the scans are not read after this

  const Dims out_dims{region.x1 - region.x0 + 1, region.y1 - region.y0 + 1, region.z1 - region.z0 + 1};
  std::array<double, 3> out_origin = grid.origin_m;
  const std::array<int, 3> first{region.x0, region.y0, region.z0};
  for (int a = 0; a < 3; ++a) out_origin[a] += opts.voxel_size_m * first[a];
  MergeResult result{volume::Volume(out_dims, opts.voxel_size_m, out_origin, volume::Element::unseen()),
                     volume::Volume(with_evidence ? out_dims : Dims{1, 1, 1}, opts.voxel_size_m, out_origin,
                                    volume::Element::empty())};
  volume::Volume& vol = result.volume;
  const Merger merger(images, grid.dims, region.x0, region.x1, opts);
  const Dims d = grid.dims;
  // Tiles of kBrickVoxels x kBrickVoxels lines of the whole grid (cut to
  // the region), in slabs of z that go to the workers one batch at a time,
  // so that progress is reported from the calling thread between batches.
  const int ty0 = region.y0 >> kBrickShift, tz0_all = region.z0 >> kBrickShift;
  const int tiles_y = (region.y1 >> kBrickShift) - ty0 + 1, tiles_z = (region.z1 >> kBrickShift) - tz0_all + 1;
  const int batches = std::clamp(tiles_z / 2, 1, 64);
  // Line (j, k) of the grid as the region's lines, cut to its x range
  // (`cut` is a worker's buffer).
  auto crop = [&](std::vector<volume::EncodedLine::Run>& runs, std::vector<volume::EncodedLine::Run>& cut) {
    if (region.x0 == 0 && region.x1 == d.x - 1) return;
    cut.clear();
    int x = 0;
    for (const volume::EncodedLine::Run& run : runs) {
      const int begin = std::max(x, region.x0), end = std::min(x + static_cast<int>(run.count), region.x1 + 1);
      if (begin < end) cut.push_back({run.element, static_cast<std::uint32_t>(end - begin)});
      x += static_cast<int>(run.count);
    }
    runs.swap(cut);
  };
  for (int b = 0; b < batches; ++b) {
    const int tz0 = static_cast<int>(std::int64_t{tiles_z} * b / batches);
    const int tz1 = static_cast<int>(std::int64_t{tiles_z} * (b + 1) / batches);
    arena.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<std::int64_t>(std::int64_t{tz0} * tiles_y, std::int64_t{tz1} * tiles_y),
          [&](const tbb::blocked_range<std::int64_t>& tiles) {
            LineAccumulator acc(d.x);
            std::vector<volume::EncodedLine::Run> runs, cut;
            std::vector<volume::Element> dense(opts.skip_far_runs ? 0 : d.x);
            const std::span<volume::Element> dense_region =
                opts.skip_far_runs ? std::span<volume::Element>()
                                   : std::span(dense).subspan(static_cast<std::size_t>(region.x0), out_dims.x);
            std::vector<Brick> bricks;
            for (std::int64_t tile = tiles.begin(); tile < tiles.end(); ++tile) {
              const int tj = ty0 + static_cast<int>(tile % tiles_y), tk = tz0_all + static_cast<int>(tile / tiles_y);
              const int j0 = std::max(region.y0, tj << kBrickShift), k0 = std::max(region.z0, tk << kBrickShift);
              const int j1 = std::min(region.y1, ((tj + 1) << kBrickShift) - 1),
                        k1 = std::min(region.z1, ((tk + 1) << kBrickShift) - 1);
              merger.decide_bricks(j0, j1, k0, k1, bricks);
              for (int k = k0; k <= k1; ++k)
                for (int j = j0; j <= j1; ++j) {
                  if (!merger.accumulate(j, k, bricks, acc)) continue;
                  const int y = j - region.y0, z = k - region.z0;
                  if (!opts.skip_far_runs) {
                    merger.encode_dense(acc, dense);
                    vol.write_line(y, z, dense_region);
                    if (with_evidence && merger.encode_dense_weak(acc, dense))
                      result.weak_evidence.write_line(y, z, dense_region);
                    continue;
                  }
                  merger.encode(acc, runs);
                  crop(runs, cut);
                  volume::EncodedLine encoded = volume::EncodedLine::encode(runs);
                  vol.exchange_line(y, z, encoded);
                  if (with_evidence && merger.encode_weak(acc, runs)) {
                    crop(runs, cut);
                    encoded = volume::EncodedLine::encode(runs);
                    result.weak_evidence.exchange_line(y, z, encoded);
                  }
                }
            }
          });
    });
    if (opts.progress) opts.progress("merge", double(b + 1) / batches);
  }
  return result;
}

}  // namespace

std::uint64_t volume_bytes(Dims dims, std::uint64_t seen_voxels, bool with_evidence) {
  const std::uint64_t lines = static_cast<std::uint64_t>(dims.y) * static_cast<std::uint64_t>(dims.z);
  return lines * sizeof(volume::EncodedLine) * (with_evidence ? 2 : 1) + seen_voxels * kSeenVoxelBytes;
}

MergeEstimate estimate_merge_memory(std::span<const scan::AlignedScan> scans, const MergeOptions& opts,
                                    bool with_evidence) {
  validate_options(opts);
  for (std::size_t s = 0; s < scans.size(); ++s) validate_scan(scans[s], s);
  return estimate(scans, opts, make_grid(scans, opts), with_evidence);
}

MergeGrid merge_grid(std::span<const scan::AlignedScan> scans, const MergeOptions& opts) {
  validate_options(opts);
  for (std::size_t s = 0; s < scans.size(); ++s) validate_scan(scans[s], s);
  const Grid grid = make_grid(scans, opts);
  return {grid.dims, grid.origin_m};
}

std::vector<std::size_t> scans_reaching(std::span<const scan::AlignedScan> scans, const MergeOptions& opts, Box box) {
  validate_options(opts);
  return reaching(footprints(scans, opts, make_grid(scans, opts), false), box, opts);
}

std::vector<RegionPlan> plan_regions(std::span<const scan::AlignedScan> scans, const MergeOptions& opts,
                                     std::span<const Box> boxes, bool with_evidence) {
  validate_options(opts);
  for (std::size_t s = 0; s < scans.size(); ++s) validate_scan(scans[s], s);
  const Grid grid = make_grid(scans, opts);
  const std::vector<ScanFootprint> prints = footprints(scans, opts, grid, true);
  std::vector<RegionPlan> out(boxes.size());
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    MergeOptions region = opts;
    region.region = boxes[b];
    const Box box = region_of(grid, region);
    out[b].scans = reaching(prints, box, opts);
    out[b].estimate = estimate_region(prints, out[b].scans, opts, grid, box, with_evidence);
  }
  return out;
}

volume::Volume merge_scans(std::span<const scan::AlignedScan> scans, const MergeOptions& opts) {
  return merge(scans, opts, false).volume;
}

MergeResult merge_scans_with_evidence(std::span<const scan::AlignedScan> scans, const MergeOptions& opts) {
  return merge(scans, opts, true);
}

}  // namespace holefill::merge
