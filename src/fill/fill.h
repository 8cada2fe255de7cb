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
#include <cstdint>
#include <optional>

#include "core/core.h"
#include "volume/volume.h"

namespace holefill::fill {

struct MinCutOptions {
  // Only UNSEEN voxels in the box are nodes; UNSEEN voxels outside it keep
  // their state and count as sink (inside). None = the whole volume.
  std::optional<Box> box{};
  ProgressFn progress{};  // stage "min-cut"
};

struct MinCutStats {
  std::int64_t nodes = 0;         // UNSEEN voxels in the graph
  std::int64_t outside = 0;       // of those, labelled outside (now EMPTY)
  std::int64_t cut_faces = 0;     // value of the minimum cut (voxel faces)
  std::size_t graph_bytes = 0;    // peak bytes held by the graph
};

// Labels the UNSEEN voxels by the minimum cut described above and turns
// those on the outside into EMPTY, in place. Deterministic: the outside set
// is the set of nodes reachable from the source in the residual graph of a
// maximum flow (the unique smallest minimum-cut source side).
MinCutStats fill_mincut(volume::Volume& volume, const MinCutOptions& opts = {});

}  // namespace holefill::fill
