#pragma once
// The holes a fill closed (fill.h).
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/core.h"
#include "volume/volume.h"

namespace holefill::fill {

// The holes a fill closed: in a filled volume (UNSEEN = inside, EMPTY =
// outside, as fill_mincut leaves it), the surface the fill made runs between
// UNSEEN voxels and EMPTY ones (or the grid's border). Derived distances
// (SEEN of weight 0: diffusion, or the shaped caps of a kept volume) are
// fill too, inside where the distance is < 0 and outside where it is >= 0,
// as extraction sees them (volume::inside_when_filled).
// A hole is a connected part of that surface: the inside fill voxels with an
// outside face neighbour, joined by 26-adjacency. Its rim is where it meets
// the observed surface: its voxels with an observed SEEN voxel (weight > 0)
// among their 26 neighbours.
struct Hole {
  int id = 0;                    // 0 = the largest (by area), then by area down
  Box box{};                     // voxel bounds of its surface voxels, inclusive
  std::array<Vec3f, 2> box_m{};  // the same in world metres (voxel centres)
  Vec3f center_m{};              // mean of its surface voxels' centres, metres
  std::int64_t voxels = 0;       // its surface voxels (inside fill with an outside face neighbour)
  std::int64_t faces = 0;        // inside-outside voxel faces: its area in voxel faces
  double area_m2 = 0;            // faces * voxel^2 (the staircase's area: up to sqrt 3 times the smooth one)
  // Its voxels next to SEEN (the band where the fill meets the observed
  // surface, a few voxels wide: a count, not a length); 0 = a surface
  // detached from the scans.
  std::int64_t rim_voxels = 0;
};

// The holes of `filled`, largest first. Cost: one pass over the volume with
// three dense slices of states in memory, plus a few words per surface
// voxel.
std::vector<Hole> find_holes(const volume::Volume& filled);

}  // namespace holefill::fill
