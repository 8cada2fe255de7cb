#pragma once
// The shaped caps written back into the volume (fill.h).
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/core.h"
#include "mesh/mesh.h"
#include "volume/volume.h"

namespace holefill::fill {

// The shaped caps, written back into the filled volume, so that a kept
// volume (reconstruct --keep-volume) holds the caps' shape and not the
// cut's flat lids: extracting it again gives the caps smooth_caps made.
//
// The caps are the triangles of `capped` with a vertex that smooth_caps
// moved (its position differs from `cut_positions`, the positions
// extraction gave it). Each cap as cut and as shaped share their border (its
// vertices did not move), so the two close a region whose voxels change
// side: the difference of the two caps' winding numbers, counted along
// lines of voxels as signed crossings. Near the shaped surface (within
// band_voxels of a cap triangle or of the observed triangles round it) a
// voxel takes its signed distance to that surface as a derived distance (a
// SEEN voxel of weight 0, volume.h), with the nearest triangle's normal;
// farther, it takes its side alone (UNSEEN inside, EMPTY outside), as the
// cut's labels are. A connected set of voxels that would change side
// without touching a voxel already on that side (a new speck or cavity,
// where two sheets of a cap come within a voxel) is put back.
//
// Only voxels the fill decided change: those UNSEEN in `before_cut` (as
// smooth_caps takes it: the volume before the cut, or its
// handles::unseen_mask) and derived ones. Observed SEEN voxels and carved
// EMPTY ones keep their values, so a cap that smooth_caps let round off a
// step of carved space by less than half a voxel is held there by the
// carving, as in the mesh.
//
// Cost: per cap, its box (the cap as cut and as shaped, grown by the band)
// held dense at a few bytes a voxel, the cap's triangles per line of the
// box, and the nearby triangles over their grown boxes; plus one pass over
// the mesh to find the nearby triangles. Nothing in proportion to the
// volume. InputError for volumes of different shapes or frames, positions
// that do not match the mesh, or a band outside [1, 4]. Growing the grid
// (grow_grid, only where a cap leaves it) copies the volume's lines once.
struct CapsVolumeOptions {
  // Half-width of the band of derived distances, voxels, [1, 4]. 1.5 covers
  // every grid edge the surface crosses (both ends lie within a voxel of
  // it) with half a voxel to spare.
  float band_voxels = 1.5f;
  // Grow the grid where a cap leaves it (as smooth_caps lets caps do where
  // the grid is not a bound): EMPTY voxels are added on the sides it leaves
  // by, enough to hold the cap and its band, and the origin moves so that
  // every voxel keeps its world position. false: the grid's border cuts
  // such a cap off, flat.
  bool grow_grid = true;
};

struct CapsVolumeStats {
  std::size_t caps = 0;             // regions of moved triangles
  std::int64_t derived_voxels = 0;  // voxels given a new derived distance
  std::int64_t made_inside = 0;     // fill voxels that were outside and are now inside
  std::int64_t made_outside = 0;    // ... inside and are now outside
  // Voxels added to the grid before and after it along x, y and z (grow_grid).
  std::array<int, 6> grown{0, 0, 0, 0, 0, 0};
  // Voxels where the crossings disagree with the voxel's side (caps that
  // cross each other): kept as they were.
  std::int64_t inconsistent_voxels = 0;
  // Voxels put back because, changed, they would have made a new piece or
  // cavity (touching no voxel already on their new side).
  std::int64_t reverted_voxels = 0;
  // Caps left as the cut made them because, shaped, they would have added a
  // handle (the marching-cubes Euler characteristic of their box dropped):
  // where a faired cap passes within a voxel of the observed surface, its
  // band's signs can join the two by a voxel.
  std::size_t caps_kept_flat = 0;
};

CapsVolumeStats write_caps_to_volume(volume::Volume& filled, const Mesh& capped, std::span<const Vec3f> cut_positions,
                                     const volume::Volume& before_cut, const CapsVolumeOptions& opts = {});

}  // namespace holefill::fill
