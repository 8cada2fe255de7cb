#pragma once
// holefill::fill: closing the holes of a merged volume by labelling its
// UNSEEN voxels inside or outside with a minimum s-t cut.
//
// Why: VRIP's hole filler treats every UNSEEN voxel as solid, so the surface
// also forms wherever UNSEEN space meets carved space, including all the
// space no line of sight crossed (behind and below the object): flat sheets
// run out to the volume's border and the genus goes up. Flooding the UNSEEN
// space from the border fails too: it leaks into the object through its
// holes. A minimum cut instead finds the smallest surface (in voxel faces)
// that separates what is known to be outside from what is known to be
// inside, which caps each hole with a near-minimal patch and labels the
// unobserved space around the object outside.
//
// The graph: one node per UNSEEN voxel; terminals are the other voxels:
// EMPTY voxels, SEEN voxels in front of the surface (distance > 0) and the
// space beyond the grid's border are the source (outside); SEEN voxels on or
// behind the surface (distance <= 0) are the sink (inside). Every voxel face
// between an UNSEEN voxel and another voxel (or the border) costs one. UNSEEN
// voxels on the source side of the minimum cut become EMPTY; the rest stay
// UNSEEN, which extraction with the VRIP rule treats as inside, so the
// extracted mesh is closed.
//
// Failure cases (documented in docs/pipeline.md): a hole wider than the
// object is thick behind it may be cut "through" the object instead of
// capped; a true tunnel whose two mouths the scanner saw but whose inside it
// did not is closed if capping it costs less than its wall; UNSEEN pockets
// sealed by SEEN voxels all around stay inside.
//
// One header per algorithm, all included here:
//   fill/mincut.h       fill_mincut: the cut (solver: detail/flow_grid.h)
//   fill/holes.h        find_holes: the holes a fill closed
//   fill/smooth_caps.h  smooth_caps: shaping the caps on the mesh
//   fill/caps_volume.h  write_caps_to_volume: the shaped caps back in the volume
#include "fill/caps_volume.h"
#include "fill/holes.h"
#include "fill/mincut.h"
#include "fill/smooth_caps.h"
