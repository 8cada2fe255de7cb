#pragma once
// holefill::synth: synthetic volumes with a known answer. A virtual
// orthographic scanner looks at an implicit shape (shapes::Shape) from a set
// of view directions and fills a volume the way merging range scans would
// (Curless & Levoy 1996): SEEN in a band around the surface where some view
// sees it, EMPTY where a line of sight passed in front of a seen surface
// (space carving), UNSEEN elsewhere (the inside, and pockets no view
// reaches). Optional noise flips EMPTY and UNSEEN voxels near their common
// boundary, imitating the jagged UNSEEN-EMPTY boundaries of real scans.
//
// Frames: the shape is centred at the world origin, lengths in metres; the
// grid is shapes::fit_grid(shape, voxel, margin), so voxel (i, j, k) has its
// centre at origin_m + voxel * (i, j, k). The work is dense (a few floats
// per voxel): meant for test volumes up to a few hundred voxels a side.
#include <cstdint>
#include <vector>

#include "core/core.h"
#include "shapes/shapes.h"
#include "volume/volume.h"

namespace holefill::synth {

struct SynthOptions {
  shapes::Kind shape = shapes::Kind::kSphere;  // the implicit shape
  float scale = 1.0f;                          // shape scale, metres (multiplies the unit shape), > 0
  float voxel = 0.05f;                         // voxel size, metres, > 0 (a unit sphere is 2 / voxel voxels across)
  int margin = 4;                              // voxels of outside around the shape's bounds, [1, 64]
  std::vector<Vec3f> view_dirs{};              // directions from the shape toward the scanner (any length > 0);
                                               // empty = `views` directions spread evenly on the sphere
  int views = 26;                              // number of even views when view_dirs is empty, [1, 1000]
  float ramp_voxels = 3.0f;                    // SEEN band: voxels with |signed distance| <= ramp, voxels, [1, 16]
  float min_cos = 0.15f;                       // a view sees a surface point only if dot(normal, view) >= min_cos
                                               // (grazing samples are dropped, as scanners do), (0, 1)
  float noise = 0.0f;                          // probability that a non-SEEN voxel near the UNSEEN-EMPTY boundary
                                               // flips (EMPTY <-> UNSEEN), [0, 1]
  int noise_band_voxels = 2;                   // "near": within this many voxels (chessboard distance) of a voxel
                                               // with a 6-neighbour of the other non-SEEN state, [0, 8]
  std::uint32_t seed = 1;                      // noise seed: the same options give the same volume
  bool carve_background = true;                // lines of sight that miss the shape carve all they cross, as
                                               // a scanner that sees a backdrop does (Curless & Levoy, sec. 5);
                                               // false = only lines ending on a surface carve, which leaves
                                               // e.g. the middle of a torus's hole UNSEEN
  int threads = 0;                             // worker threads, >= 0; 0 = all cores; the result does not depend on it
  ProgressFn progress{};                       // optional, stage "synth"
};

// The shape synthesize() scans: options.shape at the origin, scaled.
shapes::Shape synth_shape(const SynthOptions& options);

// n unit directions spread evenly over the sphere (a Fibonacci lattice);
// n = 1 gives +z. InputError if n < 1.
std::vector<Vec3f> even_directions(int n);

// Scans the shape (see the module comment). SEEN voxels hold the shape's
// signed distance in voxel units (positive outside), the weight
// sum over seeing views of dot(normal, view) (VRIP's confidence, clamped to
// the storable range), and the shape's outward normal. Throws InputError
// naming the field when an option is out of range, or when the grid would
// exceed 512^3 voxels.
volume::Volume synthesize(const SynthOptions& options);

}  // namespace holefill::synth
