#pragma once
// The minimum cut that closes a merged volume's holes (fill.h says why).
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/core.h"
#include "volume/volume.h"

namespace holefill::fill {

struct MinCutOptions {
  // Only UNSEEN voxels in the box are nodes; UNSEEN voxels outside it keep
  // their state and count as sink (inside). None = the whole volume.
  std::optional<Box> box{};
  // 1: solve the cut exactly on the voxel grid. f in [2, 8]: coarse to fine:
  // first solve with the UNSEEN voxels of each f^3 block tied together, then
  // solve exactly again only in the blocks next to the coarse cut (and those
  // touching both sides), the other UNSEEN voxels keeping their block's
  // label. Memory and time then follow the cut's area instead of the UNSEEN
  // volume; the cut found is at most what the exact cut would be where the
  // coarse cut is right, and differs from it only where the exact cut runs
  // more than f voxels away from the coarse one. 0 = automatic: 4 when the
  // box holds more than kExactLimit UNSEEN voxels, else 1.
  int coarse_factor = 0;
  int threads = 0;        // worker threads, 0 = all cores; the result is the same for any count
  ProgressFn progress{};  // stage "min-cut"
};

// Above this many UNSEEN voxels, coarse_factor 0 goes coarse to fine.
inline constexpr std::int64_t kExactLimit = 2'000'000;

struct MinCutStats {
  std::int64_t unseen = 0;        // UNSEEN voxels in the box
  std::int64_t nodes = 0;         // of those, nodes of the exact (fine) graph
  std::int64_t coarse_nodes = 0;  // blocks in the coarse graph (0 if exact)
  std::int64_t outside = 0;       // UNSEEN voxels labelled outside (now EMPTY)
  std::int64_t cut_faces = 0;     // value of the final cut (voxel faces)
  std::size_t graph_bytes = 0;    // peak bytes held by a graph
  int coarse_factor = 1;          // the factor used
  // Seconds in each step: the coarse problem (built and solved), building
  // the exact graph, its maximum flow, and relabelling the volume.
  double coarse_s = 0, build_s = 0, flow_s = 0, relabel_s = 0;
};

// Labels the UNSEEN voxels by the minimum cut described above and turns
// those on the outside into EMPTY, in place. Deterministic: the outside set
// is the set of nodes reachable from the source in the residual graph of a
// maximum flow (the unique smallest minimum-cut source side). InputError for
// an empty box or a coarse_factor outside [0, 8].
MinCutStats fill_mincut(volume::Volume& volume, const MinCutOptions& opts = {});

}  // namespace holefill::fill
