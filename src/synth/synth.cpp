#include "synth/synth.h"
#include "core/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

namespace holefill::synth {

namespace {

constexpr std::int64_t kMaxVoxels = std::int64_t{512} * 512 * 512;
// Ray marching step along a line of sight, voxels: the shape's band is
// several voxels thick, so half a voxel cannot step over a surface that
// a grid sample could resolve.
constexpr float kRayStepVoxels = 0.5f;
// How far (voxels) a surface point may lie below the first crossing seen at
// its pixel and still count as that crossing: covers the ray step, the
// interpolation of the depth map and the distance estimate of the shape.
constexpr float kVisibilityToleranceVoxels = 1.0f;

std::string field_error(const char* field, const std::string& value, const char* range) {
  return std::string("synth: ") + field + " " + value + " not in " + range;
}

void validate(const SynthOptions& o) {
  auto check = [](bool ok, const char* field, double value, const char* range) {
    if (!ok) throw InputError(field_error(field, std::to_string(value), range));
  };
  check(o.scale > 0 && std::isfinite(o.scale), "scale", o.scale, "(0, inf)");
  check(o.voxel > 0 && std::isfinite(o.voxel), "voxel", o.voxel, "(0, inf)");
  check(o.margin >= 1 && o.margin <= 64, "margin", o.margin, "[1, 64]");
  check(o.views >= 1 && o.views <= 1000, "views", o.views, "[1, 1000]");
  check(o.ramp_voxels >= 1 && o.ramp_voxels <= 16, "ramp_voxels", o.ramp_voxels, "[1, 16]");
  check(o.min_cos > 0 && o.min_cos < 1, "min_cos", o.min_cos, "(0, 1)");
  check(o.noise >= 0 && o.noise <= 1, "noise", o.noise, "[0, 1]");
  check(o.noise_band_voxels >= 0 && o.noise_band_voxels <= 8, "noise_band_voxels", o.noise_band_voxels, "[0, 8]");
  check(o.threads >= 0, "threads", o.threads, "[0, inf)");
  for (std::size_t i = 0; i < o.view_dirs.size(); ++i) {
    const float n = norm(o.view_dirs[i]);
    if (!(n > 0) || !std::isfinite(n))
      throw InputError("synth: view_dirs[" + std::to_string(i) + "] is not a non-zero finite direction");
  }
}

// The dense fields of the grid, x fastest.
struct Grid {
  Dims dims;
  std::vector<float> distance;  // shape value in voxel units, positive outside

  std::int64_t at(int x, int y, int z) const { return (std::int64_t{z} * dims.y + y) * dims.x + x; }

  // Trilinear distance at a point in voxel-index coordinates; outside the
  // grid is outside (the grid has a margin of outside all round).
  float sample(Vec3f p) const {
    if (!(p.x >= 0 && p.y >= 0 && p.z >= 0 && p.x <= dims.x - 1 && p.y <= dims.y - 1 && p.z <= dims.z - 1))
      return std::numeric_limits<float>::max();
    const int x = std::min(static_cast<int>(p.x), dims.x - 2);
    const int y = std::min(static_cast<int>(p.y), dims.y - 2);
    const int z = std::min(static_cast<int>(p.z), dims.z - 2);
    const float fx = p.x - x, fy = p.y - y, fz = p.z - z;
    auto v = [&](int dx, int dy, int dz) { return distance[at(x + dx, y + dy, z + dz)]; };
    const float c00 = v(0, 0, 0) + (v(1, 0, 0) - v(0, 0, 0)) * fx;
    const float c10 = v(0, 1, 0) + (v(1, 1, 0) - v(0, 1, 0)) * fx;
    const float c01 = v(0, 0, 1) + (v(1, 0, 1) - v(0, 0, 1)) * fx;
    const float c11 = v(0, 1, 1) + (v(1, 1, 1) - v(0, 1, 1)) * fx;
    const float c0 = c00 + (c10 - c00) * fy;
    const float c1 = c01 + (c11 - c01) * fy;
    return c0 + (c1 - c0) * fz;
  }
};

// One orthographic view: a depth map of the first surface crossing along
// each line of sight, as the height h along the view direction (toward the
// scanner) above the plane through the grid centre. Pixels are one voxel.
class DepthView {
 public:
  DepthView(Vec3f dir, const Grid& grid, const shapes::Shape& shape, Vec3f origin, float voxel, float min_cos)
      : v_(normalized(dir)) {
    // An orthonormal basis (a, b, v) with a not parallel to v.
    const Vec3f helper = std::fabs(v_.z) < 0.9f ? Vec3f{0, 0, 1} : Vec3f{1, 0, 0};
    a_ = normalized(cross(helper, v_));
    b_ = cross(v_, a_);
    centre_ = Vec3f{grid.dims.x - 1.0f, grid.dims.y - 1.0f, grid.dims.z - 1.0f} * 0.5f;
    half_ = 0.5f * norm(Vec3f{float(grid.dims.x), float(grid.dims.y), float(grid.dims.z)}) + 1.0f;
    size_ = 2 * static_cast<int>(std::ceil(half_)) + 1;
    hit_.assign(static_cast<std::size_t>(size_) * size_, kMiss);
    valid_.assign(hit_.size(), 0);
    tbb::parallel_for(0, size_, [&](int iw) {
      for (int iu = 0; iu < size_; ++iu) trace(iu, iw, grid, shape, origin, voxel, min_cos);
    });
  }

  Vec3f dir() const { return v_; }

  struct Projection {
    float u, w, h;  // pixel coordinates (fractional) and height
  };
  Projection project(Vec3f p) const {
    const Vec3f d = p - centre_;
    return {dot(d, a_) + half_int(), dot(d, b_) + half_int(), dot(d, v_)};
  }

  // The first crossing's height at the nearest pixel, and whether that
  // crossing is a usable (non-grazing) range sample; NaN for a miss.
  float nearest_hit(const Projection& p, bool* valid) const {
    const int iu = static_cast<int>(std::lround(p.u)), iw = static_cast<int>(std::lround(p.w));
    if (iu < 0 || iw < 0 || iu >= size_ || iw >= size_) {
      *valid = false;
      return kMiss;
    }
    const std::size_t i = static_cast<std::size_t>(iw) * size_ + iu;
    *valid = valid_[i] != 0;
    return hit_[i];
  }

  // The first crossing's height interpolated bilinearly, or the nearest
  // pixel's where a neighbour missed (at a silhouette).
  float interpolated_hit(const Projection& p) const {
    const int iu = static_cast<int>(std::floor(p.u)), iw = static_cast<int>(std::floor(p.w));
    if (iu < 0 || iw < 0 || iu + 1 >= size_ || iw + 1 >= size_) return kMiss;
    const float fu = p.u - iu, fw = p.w - iw;
    auto h = [&](int du, int dw) { return hit_[static_cast<std::size_t>(iw + dw) * size_ + iu + du]; };
    const float h00 = h(0, 0), h10 = h(1, 0), h01 = h(0, 1), h11 = h(1, 1);
    if (std::isnan(h00) || std::isnan(h10) || std::isnan(h01) || std::isnan(h11)) {
      bool valid = false;
      return nearest_hit(p, &valid);
    }
    return (h00 * (1 - fu) + h10 * fu) * (1 - fw) + (h01 * (1 - fu) + h11 * fu) * fw;
  }

 private:
  static constexpr float kMiss = std::numeric_limits<float>::quiet_NaN();

  float half_int() const { return static_cast<float>(size_ / 2); }

  void trace(int iu, int iw, const Grid& grid, const shapes::Shape& shape, Vec3f origin, float voxel, float min_cos) {
    const Vec3f foot = centre_ + a_ * (iu - half_int()) + b_ * (iw - half_int());
    float prev = std::numeric_limits<float>::max();
    for (float h = half_; h >= -half_; h -= kRayStepVoxels) {
      const float value = grid.sample(foot + v_ * h);
      if (value < 0) {
        // Linear refinement between the last outside sample and this one.
        const float hit = prev == std::numeric_limits<float>::max() ? h : h + kRayStepVoxels * value / (value - prev);
        const std::size_t i = static_cast<std::size_t>(iw) * size_ + iu;
        hit_[i] = hit;
        const Vec3f p_index = foot + v_ * hit;
        const Vec3f n = shape.normal(origin + p_index * voxel);
        valid_[i] = dot(n, v_) >= min_cos ? 1 : 0;
        return;
      }
      prev = value;
    }
  }

  Vec3f v_, a_, b_, centre_;
  float half_ = 0;
  int size_ = 0;
  std::vector<float> hit_;
  std::vector<std::uint8_t> valid_;
};

// Marks the non-SEEN voxels within `band` (chessboard distance) of a voxel
// that has a 6-neighbour of the other non-SEEN state.
std::vector<std::uint8_t> noise_band(const std::vector<volume::State>& state, Dims d, int band) {
  const auto at = [&](int x, int y, int z) { return (std::int64_t{z} * d.y + y) * d.x + x; };
  std::vector<std::uint8_t> mark(state.size(), 0);
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y)
      for (int x = 0; x < d.x; ++x) {
        const volume::State s = state[at(x, y, z)];
        if (s == volume::State::kSeen) continue;
        const volume::State other = s == volume::State::kEmpty ? volume::State::kUnseen : volume::State::kEmpty;
        const int nb[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
        for (const auto& o : nb) {
          const int X = x + o[0], Y = y + o[1], Z = z + o[2];
          if (X < 0 || Y < 0 || Z < 0 || X >= d.x || Y >= d.y || Z >= d.z) continue;
          if (state[at(X, Y, Z)] == other) {
            mark[at(x, y, z)] = 1;
            break;
          }
        }
      }
  // Grow by one voxel per pass along each axis in turn: `band` passes give
  // the (2 band + 1)^3 box.
  for (int pass = 0; pass < band; ++pass)
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<std::uint8_t> next = mark;
      for (int z = 0; z < d.z; ++z)
        for (int y = 0; y < d.y; ++y)
          for (int x = 0; x < d.x; ++x) {
            if (!mark[at(x, y, z)]) continue;
            for (int s = -1; s <= 1; s += 2) {
              const int X = x + (axis == 0 ? s : 0), Y = y + (axis == 1 ? s : 0), Z = z + (axis == 2 ? s : 0);
              if (X < 0 || Y < 0 || Z < 0 || X >= d.x || Y >= d.y || Z >= d.z) continue;
              next[at(X, Y, Z)] = 1;
            }
          }
      mark.swap(next);
    }
  for (std::size_t i = 0; i < mark.size(); ++i)
    if (state[i] == volume::State::kSeen) mark[i] = 0;
  return mark;
}

}  // namespace

shapes::Shape synth_shape(const SynthOptions& options) {
  shapes::Shape shape;
  shape.kind = options.shape;
  shape.center = {0, 0, 0};
  shape.scale = options.scale;
  return shape;
}

std::vector<Vec3f> even_directions(int n) {
  if (n < 1) throw InputError("synth: views " + std::to_string(n) + " not in [1, 1000]");
  if (n == 1) return {Vec3f{0, 0, 1}};
  std::vector<Vec3f> dirs;
  dirs.reserve(static_cast<std::size_t>(n));
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden * i;
    dirs.push_back(
        {static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)), static_cast<float>(z)});
  }
  return dirs;
}

volume::Volume synthesize(const SynthOptions& options) {
  validate(options);
  const shapes::Shape shape = synth_shape(options);
  const shapes::GridFit fit = shapes::fit_grid(shape, options.voxel, options.margin);
  const Dims dims = fit.dims;
  if (dims.x < 2 || dims.y < 2 || dims.z < 2 || dims.count() > kMaxVoxels)
    throw InputError("synth: grid " + std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                     std::to_string(dims.z) + " is not within 2^3 .. 512^3 voxels (voxel " +
                     std::to_string(options.voxel) + ")");
  const float voxel = options.voxel;
  const ProgressFn& progress = options.progress;
  auto report = [&](double f) {
    if (progress) progress("synth", f);
  };

  tbb::task_arena arena(arena_threads(options.threads));

  Grid grid{dims, shapes::sample(shape, dims, fit.origin, voxel)};
  for (float& v : grid.distance) v /= voxel;

  const std::vector<Vec3f> dirs = options.view_dirs.empty() ? even_directions(options.views) : options.view_dirs;
  std::vector<DepthView> views;
  views.reserve(dirs.size());
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    arena.execute([&] { views.emplace_back(dirs[i], grid, shape, fit.origin, voxel, options.min_cos); });
    report(0.8 * (i + 1) / dirs.size());
  }

  // Classify every voxel. A band voxel is SEEN when the surface point
  // nearest to it (along the shape's normal) is the first crossing of some
  // non-grazing line of sight; other outside voxels are EMPTY when a usable
  // line of sight passes them before reaching the surface.
  std::vector<volume::State> state(static_cast<std::size_t>(dims.count()), volume::State::kUnseen);
  std::vector<float> weight(state.size(), 0.0f);
  std::vector<Vec3f> normal(state.size());
  const float ramp = options.ramp_voxels;
  arena.execute([&] {
    tbb::parallel_for(0, dims.z, [&](int z) {
      for (int y = 0; y < dims.y; ++y)
        for (int x = 0; x < dims.x; ++x) {
          const std::int64_t i = grid.at(x, y, z);
          const float d = grid.distance[i];
          const Vec3f p{float(x), float(y), float(z)};
          if (std::fabs(d) <= ramp) {
            const Vec3f n = shape.normal(fit.origin + p * voxel);
            const Vec3f q = p - n * d;
            float w = 0;
            for (const DepthView& view : views) {
              const float c = dot(n, view.dir());
              if (c < options.min_cos) continue;
              const DepthView::Projection pq = view.project(q);
              const float hit = view.interpolated_hit(pq);
              if (!std::isnan(hit) && pq.h >= hit - kVisibilityToleranceVoxels) w += c;
            }
            if (w > 0) {
              state[i] = volume::State::kSeen;
              weight[i] = w;
              normal[i] = n;
              continue;
            }
          }
          if (d <= 0) continue;
          for (const DepthView& view : views) {
            const DepthView::Projection pp = view.project(p);
            bool valid = false;
            const float hit = view.nearest_hit(pp, &valid);
            if (std::isnan(hit) ? options.carve_background : (valid && pp.h > hit)) {
              state[i] = volume::State::kEmpty;
              break;
            }
          }
        }
    });
  });
  report(0.9);

  if (options.noise > 0) {
    const std::vector<std::uint8_t> band = noise_band(state, dims, options.noise_band_voxels);
    // A 24-bit uniform from mt19937's raw output: the same on every
    // platform, unlike std::uniform_real_distribution.
    std::mt19937 rng(options.seed);
    const auto threshold = static_cast<std::uint32_t>(std::lround(options.noise * double(1u << 24)));
    for (int z = 1; z + 1 < dims.z; ++z)
      for (int y = 1; y + 1 < dims.y; ++y)
        for (int x = 1; x + 1 < dims.x; ++x) {
          const std::int64_t i = grid.at(x, y, z);
          if (!band[i]) continue;
          if ((rng() >> 8) < threshold)
            state[i] = state[i] == volume::State::kEmpty ? volume::State::kUnseen : volume::State::kEmpty;
        }
  }

  const auto origin = fit.origin;
  volume::Volume vol(dims, voxel, {origin.x, origin.y, origin.z});
  arena.execute([&] {
    tbb::parallel_for(0, dims.z, [&](int z) {
      std::vector<volume::Element> line(static_cast<std::size_t>(dims.x));
      for (int y = 0; y < dims.y; ++y) {
        for (int x = 0; x < dims.x; ++x) {
          const std::int64_t i = grid.at(x, y, z);
          switch (state[i]) {
            case volume::State::kSeen: line[x] = volume::Element::seen(grid.distance[i], weight[i], normal[i]); break;
            case volume::State::kEmpty: line[x] = volume::Element::empty(); break;
            case volume::State::kUnseen: line[x] = volume::Element::unseen(); break;
          }
        }
        vol.write_line(y, z, line);
      }
    });
  });
  report(1.0);
  return vol;
}

}  // namespace holefill::synth
