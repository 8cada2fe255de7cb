// Implicit shapes of known genus. Distances are exact for the sphere, the
// torus, the cylinder and the box; unions of tori and the statue's parts use
// a polynomial smooth minimum (blend radius kBlend), which keeps |gradient|
// near 1 away from the blend and adds at most kBlend / 4 to the shape there.
#include "shapes/shapes.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "mesh/mesh.h"

namespace holefill::shapes {

namespace {

// Unit-shape dimensions.
constexpr float kSphereRadius = 1.0f;
constexpr float kTorusMajor = 1.0f;   // ring radius
constexpr float kTorusMinor = 0.35f;  // tube radius
// Centre spacing of tori side by side along x: their tubes overlap enough to
// fill the lens between two neighbours, while each hole keeps a clearance of
// 0.35 (= spacing - major - 2 * minor) from the neighbour's tube.
constexpr float kTorusSpacing = 1.7f;
constexpr float kBlend = 0.1f;
// Pocket sphere: a channel (capsule) from above the north pole down to a
// chamber inside the sphere; the chamber is wider than the channel, so lines
// of sight through the mouth do not reach most of its walls.
constexpr float kMouthRadius = 0.15f;
constexpr float kMouthTop = 1.3f;
constexpr float kMouthBottom = 0.1f;
constexpr float kChamberRadius = 0.45f;
constexpr float kChamberZ = -0.1f;
// Upright cylinder (axis y) and box.
constexpr float kCylinderRadius = 0.6f;
constexpr float kCylinderHalfHeight = 0.8f;
constexpr Vec3f kBoxHalf{0.7f, 0.5f, 0.6f};
// Statue: plinth, body (a vertical capsule whose lower end sinks into the
// plinth) and head. The body's lowest point stays 0.22 above the plinth's
// bottom, more than kBlend, so the blend leaves the bottom face exactly flat.
constexpr Vec3f kPlinthHalf{0.6f, 0.2f, 0.6f};
constexpr float kPlinthCenterY = -0.75f;  // bottom face at -0.95
constexpr float kBodyRadius = 0.38f;
constexpr float kBodyLowY = -0.35f;  // the capsule's axis segment
constexpr float kBodyHighY = 0.15f;
constexpr float kHeadRadius = 0.28f;
constexpr float kHeadCenterY = 0.67f;  // top at 0.95

float smooth_min(float a, float b, float k) {
  const float h = std::clamp(0.5f + 0.5f * (b - a) / k, 0.0f, 1.0f);
  return b + (a - b) * h - k * h * (1.0f - h);
}

float torus(Vec3f q) {
  const float ring = std::sqrt(q.x * q.x + q.y * q.y) - kTorusMajor;
  return std::sqrt(ring * ring + q.z * q.z) - kTorusMinor;
}

float tori_row(Vec3f q, int count) {
  const float first = -0.5f * kTorusSpacing * static_cast<float>(count - 1);
  float d = torus(q - Vec3f{first, 0, 0});
  for (int i = 1; i < count; ++i) {
    d = smooth_min(d, torus(q - Vec3f{first + kTorusSpacing * static_cast<float>(i), 0, 0}), kBlend);
  }
  return d;
}

float pocket_sphere(Vec3f q) {
  const float sphere = norm(q) - kSphereRadius;
  const float along = std::clamp(q.z, kMouthBottom, kMouthTop);
  const float channel = norm(q - Vec3f{0, 0, along}) - kMouthRadius;
  const float chamber = norm(q - Vec3f{0, 0, kChamberZ}) - kChamberRadius;
  return std::max(sphere, -std::min(channel, chamber));
}

// Exact signed distance of an axis-aligned box of half extents `half` about
// the origin.
float box(Vec3f q, Vec3f half) {
  const Vec3f d{std::abs(q.x) - half.x, std::abs(q.y) - half.y, std::abs(q.z) - half.z};
  const Vec3f out{std::max(d.x, 0.0f), std::max(d.y, 0.0f), std::max(d.z, 0.0f)};
  return norm(out) + std::min(std::max({d.x, d.y, d.z}), 0.0f);
}

// Exact signed distance of a capped cylinder about the y axis, centred at
// the origin.
float cylinder(Vec3f q, float radius, float half_height) {
  const float dr = std::sqrt(q.x * q.x + q.z * q.z) - radius;
  const float dy = std::abs(q.y) - half_height;
  const float outside = std::hypot(std::max(dr, 0.0f), std::max(dy, 0.0f));
  return outside + std::min(std::max(dr, dy), 0.0f);
}

float statue(Vec3f q) {
  const float plinth = box(q - Vec3f{0, kPlinthCenterY, 0}, kPlinthHalf);
  const float along = std::clamp(q.y, kBodyLowY, kBodyHighY);
  const float body = norm(q - Vec3f{0, along, 0}) - kBodyRadius;
  const float head = norm(q - Vec3f{0, kHeadCenterY, 0}) - kHeadRadius;
  return smooth_min(smooth_min(plinth, body, kBlend), head, kBlend);
}

// Half extents of the unit shape's bounds around its centre.
Vec3f unit_half_extent(Kind kind) {
  const float ring = kTorusMajor + kTorusMinor;
  switch (kind) {
    case Kind::kSphere:
    case Kind::kPocketSphere: return {kSphereRadius, kSphereRadius, kSphereRadius};
    case Kind::kTorus: return {ring, ring, kTorusMinor};
    case Kind::kDoubleTorus:
      return Vec3f{0.5f * kTorusSpacing + ring, ring, kTorusMinor} + Vec3f{1, 1, 1} * (kBlend / 4);
    case Kind::kTripleTorus: return Vec3f{kTorusSpacing + ring, ring, kTorusMinor} + Vec3f{1, 1, 1} * (kBlend / 4);
    case Kind::kCylinder: return {kCylinderRadius, kCylinderHalfHeight, kCylinderRadius};
    case Kind::kBox: return kBoxHalf;
    // The blends lie well inside the plinth's sides and away from the top of
    // the head and the bottom of the plinth, so they do not widen the bounds.
    case Kind::kStatue: return {kPlinthHalf.x, kHeadCenterY + kHeadRadius, kPlinthHalf.z};
  }
  return {};
}

// Evaluates the shape row by row, so shape_mesh needs no dense field.
class ShapeSampler final : public mesh::ScalarSampler {
 public:
  ShapeSampler(const Shape& shape, Dims dims, Vec3f origin, float voxel)
      : shape_(shape), dims_(dims), origin_(origin), voxel_(voxel) {}
  Dims dims() const override { return dims_; }
  void sample_row(int y, int z, std::span<float> out) const override {
    const Vec3f start = origin_ + Vec3f{0, static_cast<float>(y), static_cast<float>(z)} * voxel_;
    for (int x = 0; x < dims_.x; ++x) {
      out[x] = shape_.value(start + Vec3f{static_cast<float>(x) * voxel_, 0, 0});
    }
  }

 private:
  const Shape& shape_;
  Dims dims_;
  Vec3f origin_;
  float voxel_;
};

void check_voxel(float voxel, const char* where) {
  if (!(voxel > 0.0f) || !std::isfinite(voxel)) {
    throw InputError(std::string(where) + ": voxel " + std::to_string(voxel) + " must be finite and > 0");
  }
}

}  // namespace

Kind parse_kind(std::string_view text) {
  for (Kind k : {Kind::kSphere, Kind::kTorus, Kind::kDoubleTorus, Kind::kTripleTorus, Kind::kPocketSphere,
                 Kind::kCylinder, Kind::kBox, Kind::kStatue}) {
    if (name(k) == text) return k;
  }
  throw InputError("shape '" + std::string(text) +
                   "': expected sphere, torus, double-torus, triple-torus, pocket-sphere, cylinder, box or statue");
}

std::string_view name(Kind kind) {
  switch (kind) {
    case Kind::kSphere: return "sphere";
    case Kind::kTorus: return "torus";
    case Kind::kDoubleTorus: return "double-torus";
    case Kind::kTripleTorus: return "triple-torus";
    case Kind::kPocketSphere: return "pocket-sphere";
    case Kind::kCylinder: return "cylinder";
    case Kind::kBox: return "box";
    case Kind::kStatue: return "statue";
  }
  return "unknown";
}

float Shape::value(Vec3f p) const {
  const Vec3f q = (p - center) / scale;
  float d = 0;
  switch (kind) {
    case Kind::kSphere: d = norm(q) - kSphereRadius; break;
    case Kind::kTorus: d = torus(q); break;
    case Kind::kDoubleTorus: d = tori_row(q, 2); break;
    case Kind::kTripleTorus: d = tori_row(q, 3); break;
    case Kind::kPocketSphere: d = pocket_sphere(q); break;
    case Kind::kCylinder: d = cylinder(q, kCylinderRadius, kCylinderHalfHeight); break;
    case Kind::kBox: d = box(q, kBoxHalf); break;
    case Kind::kStatue: d = statue(q); break;
  }
  return d * scale;
}

Vec3f Shape::normal(Vec3f p) const {
  const float h = 1e-3f * scale;
  const Vec3f g{value(p + Vec3f{h, 0, 0}) - value(p - Vec3f{h, 0, 0}),
                value(p + Vec3f{0, h, 0}) - value(p - Vec3f{0, h, 0}),
                value(p + Vec3f{0, 0, h}) - value(p - Vec3f{0, 0, h})};
  return normalized(g);
}

Vec3f Shape::bounds_min() const { return center - unit_half_extent(kind) * scale; }
Vec3f Shape::bounds_max() const { return center + unit_half_extent(kind) * scale; }

int Shape::genus() const {
  switch (kind) {
    case Kind::kSphere: return 0;
    case Kind::kTorus: return 1;
    case Kind::kDoubleTorus: return 2;
    case Kind::kTripleTorus: return 3;
    case Kind::kPocketSphere:
    case Kind::kCylinder:
    case Kind::kBox:
    case Kind::kStatue: return 0;
  }
  return 0;
}

std::vector<float> sample(const Shape& shape, Dims dims, Vec3f origin, float voxel) {
  check_voxel(voxel, "shapes::sample");
  if (dims.x < 0 || dims.y < 0 || dims.z < 0) {
    throw InputError("shapes::sample: negative dims " + std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                     std::to_string(dims.z));
  }
  std::vector<float> values(static_cast<std::size_t>(dims.count()));
  const ShapeSampler sampler(shape, dims, origin, voxel);
  tbb::parallel_for(0, dims.z, [&](int z) {
    for (int y = 0; y < dims.y; ++y) {
      const std::size_t start = (static_cast<std::size_t>(z) * dims.y + y) * dims.x;
      sampler.sample_row(y, z, std::span<float>(values.data() + start, static_cast<std::size_t>(dims.x)));
    }
  });
  return values;
}

GridFit fit_grid(const Shape& shape, float voxel, int margin_voxels) {
  check_voxel(voxel, "shapes::fit_grid");
  if (margin_voxels < 0) {
    throw InputError("shapes::fit_grid: margin_voxels " + std::to_string(margin_voxels) + " must be >= 0");
  }
  const Vec3f lo = shape.bounds_min();
  const Vec3f hi = shape.bounds_max();
  GridFit fit;
  std::array<int, 3> n{};
  for (int a = 0; a < 3; ++a) {
    const double cells = std::ceil(static_cast<double>(hi[a] - lo[a]) / voxel);
    const double count = cells + 1 + 2.0 * margin_voxels;
    if (!(count <= 1 << 20)) {
      throw InputError("shapes::fit_grid: voxel " + std::to_string(voxel) + " needs " + std::to_string(count) +
                       " samples along an axis (max 2^20)");
    }
    n[a] = static_cast<int>(count);
    // Centre the grid on the bounds, so the margin is the same on both sides.
    const float centre = 0.5f * (lo[a] + hi[a]);
    fit.origin[a] = centre - 0.5f * static_cast<float>(n[a] - 1) * voxel;
  }
  fit.dims = {n[0], n[1], n[2]};
  return fit;
}

Mesh shape_mesh(const Shape& shape, float voxel) {
  const GridFit fit = fit_grid(shape, voxel);
  const ShapeSampler sampler(shape, fit.dims, fit.origin, voxel);
  mesh::MarchingCubesOptions opts;
  opts.origin = fit.origin;
  opts.voxel_size = voxel;
  return mesh::marching_cubes(sampler, opts);
}

}  // namespace holefill::shapes
