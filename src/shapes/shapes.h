#pragma once
// holefill::shapes: implicit shapes with a known genus, for tests, demos and
// the virtual scanner: sphere, torus, double torus, triple torus, a sphere
// with a pocket that a scanner cannot see into, and solids with flat faces
// and sharp edges that stand on a turntable: an upright cylinder, a box and
// a statue on a plinth.
#include <string_view>
#include <vector>

#include "core/core.h"

namespace holefill::shapes {

enum class Kind { kSphere, kTorus, kDoubleTorus, kTripleTorus, kPocketSphere, kCylinder, kBox, kStatue };

// Parses "sphere", "torus", "double-torus", "triple-torus", "pocket-sphere",
// "cylinder", "box", "statue"; InputError otherwise.
Kind parse_kind(std::string_view name);
std::string_view name(Kind kind);

// An implicit shape of unit scale centred at `center` (metres, or any unit):
// value(p) < 0 inside, > 0 outside, approximately the signed distance near
// the surface (|gradient| close to 1 within a band around it; across the
// creases of the cylinder, the box and the statue the gradient jumps, and
// in the statue's blends it is h ga + (1 - h) gb of its parts' gradients).
//
// The unit shapes, world +y up (the turntable axis), centred on their
// bounds:
//   sphere         radius 1
//   torus          ring radius 1, tube radius 0.35, axis z
//   double-torus, triple-torus
//                  tori side by side along x, 1.7 apart, smoothly blended
//   pocket-sphere  radius 1, a channel from the +z pole into a wider chamber
//   cylinder       axis y, radius 0.6, height 1.6, flat ends with sharp edges
//                  (exact signed distance)
//   box            half extents 0.7 x 0.5 x 0.6 (exact signed distance)
//   statue         a plinth (box, half extents 0.6 x 0.2 x 0.6, its bottom
//                  face at y = -0.95 the shape's lowest, flat and horizontal),
//                  a body (vertical capsule, radius 0.38) and a head (sphere,
//                  radius 0.28, top at y = 0.95), smoothly blended into one
//                  solid of genus 0 (blend radius 0.1, kept away from the
//                  plinth's bottom face, so that face is exact)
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
  // The genus of the surface: 0, 1, 2, 3 for the sphere and the tori; 0 for
  // the pocket sphere, the cylinder, the box and the statue.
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
