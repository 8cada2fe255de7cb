#pragma once
// holefill::shapes: implicit shapes with a known genus, for tests, demos and
// the virtual scanner: sphere, torus, double torus, triple torus, and a
// sphere with a pocket that a scanner cannot see into.
#include <string_view>
#include <vector>

#include "core/core.h"

namespace holefill::shapes {

enum class Kind { kSphere, kTorus, kDoubleTorus, kTripleTorus, kPocketSphere };

// Parses "sphere", "torus", "double-torus", "triple-torus", "pocket-sphere";
// InputError otherwise.
Kind parse_kind(std::string_view name);
std::string_view name(Kind kind);

// An implicit shape of unit scale centred at `center` (metres, or any unit):
// value(p) < 0 inside, > 0 outside, approximately the signed distance near
// the surface (|gradient| close to 1 within a band around it).
struct Shape {
  Kind kind = Kind::kSphere;
  Vec3f center{};
  float scale = 1.0f;  // multiplies every length of the unit shape

  float value(Vec3f p) const;
  // Gradient by central differences (normalized), pointing outward.
  Vec3f normal(Vec3f p) const;
  // Axis-aligned bounds of the surface (min, max corners), with no margin.
  Vec3f bounds_min() const;
  Vec3f bounds_max() const;
  // The genus of the surface: 0, 1, 2, 3 (and 0 for the pocket sphere).
  int genus() const;
};

// Samples shape.value on a grid of `dims` samples at origin + voxel*(i,j,k),
// x fastest, then y, then z.
std::vector<float> sample(const Shape& shape, Dims dims, Vec3f origin, float voxel);

// A grid that holds the shape with `margin_voxels` samples of outside on each
// side at spacing `voxel`: the dims and the origin of sample (0,0,0).
struct GridFit {
  Dims dims;
  Vec3f origin;
};
GridFit fit_grid(const Shape& shape, float voxel, int margin_voxels = 2);

// The shape's surface as a closed mesh, by marching cubes at `voxel`.
Mesh shape_mesh(const Shape& shape, float voxel);

}  // namespace holefill::shapes
