#pragma once
// holefill::view: the session behind `holefill view` (the thesis's volume
// viewer, sections 3.2 and 3.4), without any HTTP: one volume, the operators
// applied to it with their undo records as an undo/redo history, the log of
// what is applied exported as a recipe file that `holefill ops --recipe`
// replays byte for byte, slices as PNG, a voxel probe, saving below a root
// folder, and the mesh of the current volume with its topology report.
//
// Thread safety: every member function may be called from any thread at
// once. Reads (slices, probes, info) share a lock; anything that changes the
// volume or the history takes it exclusively, so operations from two
// clients are serialised and the history stays consistent.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <shared_mutex>
#include <string>
#include <string_view>
#include <vector>

#include "core/core.h"
#include "fill/fill.h"
#include "mesh/mesh.h"
#include "ops/ops.h"
#include "slice/slice.h"
#include "volume/volume.h"

namespace holefill::view {

struct SessionOptions {
  // Saves go only below this folder (it must exist); made canonical once.
  std::filesystem::path root = ".";
  float expand_tolerance_deg = 22.5f;  // expand: as ops::SweepOptions (and `holefill ops`' default)
  int threads = 0;                     // sweeps: 0 = all cores; results do not depend on it
  int max_history = 256;               // undo levels kept, >= 1; older steps stay in the log but cannot be undone
};

// One applied operation, as logged and exported.
struct LogEntry {
  ops::BoxedStep step{};  // operator, sweeps (diffuse: reach) and the box, clipped to the volume
  std::int64_t voxels_changed = 0;
};

// The counts and history the page shows after every change.
struct Summary {
  Dims dims{};
  double voxel_size_m = 0;
  std::array<double, 3> origin_m{};
  std::int64_t empty = 0, unseen = 0, seen = 0;  // voxels by state
  float max_weight = 0;                          // of any SEEN voxel (the weights view's red)
  std::vector<LogEntry> log{};                   // applied and not undone, oldest first
  int undo_depth = 0;                            // newest log entries that undo() can take back
  int redo_depth = 0;                            // undone steps that redo() can reapply
  std::uint64_t revision = 0;                    // changes by every apply, undo and redo
};

// The voxel under the mouse.
struct Probe {
  int x = 0, y = 0, z = 0;
  std::array<double, 3> world_mm{};  // voxel centre, world millimetres
  volume::Element element{};
};

// A mesh of the current volume for the 3D view.
enum class MeshFill {
  kNone,  // SEEN distances only: open where the scans had holes
  kVrip,  // UNSEEN inside, EMPTY outside: closed
  kCut,   // fill::fill_mincut on a copy, then as kVrip (holefill's default filler)
};
// Parses "none", "vrip", "cut"; InputError naming `what` otherwise.
MeshFill parse_mesh_fill(std::string_view text, std::string_view what);

struct MeshResult {
  Mesh mesh{};  // world metres
  holefill::mesh::TopologyReport report{};
  std::vector<std::array<std::uint32_t, 2>> boundary_edges{};  // edges in exactly one face (vertex pairs)
  double seconds = 0;                                          // extraction time
};

class Session {
 public:
  // InputError if opts.root is not an existing folder or max_history < 1.
  Session(volume::Volume volume, SessionOptions opts = {});

  Summary summary() const;
  Dims dims() const { return dims_; }  // never changes

  // Slice `index` along `axis`, one pixel per voxel (slice::render_slice's
  // layout, no legend), as PNG; the weights view scales to the volume's
  // max_weight. InputError for an index out of range.
  std::vector<std::uint8_t> slice_png(slice::Axis axis, int index, slice::SliceView view) const;

  // InputError unless the voxel lies in the volume.
  Probe probe(int x, int y, int z) const;

  // Applies `step` (sweeps of a sweep operator, or one diffuse() of reach
  // step.sweeps) to its box clipped to the volume (no box = whole volume),
  // keeping the undo record; clears the redo history. InputError for a box
  // that does not meet the volume or a step out of range (as ops).
  LogEntry apply(const ops::BoxedStep& step);
  // Undo the newest applied step / redo the newest undone one; false if
  // there is none.
  bool undo();
  bool redo();

  // The log as a recipe file (ops::format_recipe_file).
  std::string recipe() const;

  // Writes the volume (.hfv, atomically) to `relative` below the root. A
  // failed save leaves any old file intact. InputError for a path that is
  // absolute, has a '..' part, does not end in .hfv, or resolves (through
  // symbolic links) outside the root; IoError if it cannot be written.
  std::filesystem::path save_volume(std::string_view relative) const;
  // Writes a PNG of every slice along `axis` in `view` (legend included,
  // as `holefill slice --all`) into folder `relative` below the root
  // (created if missing; same path rules, no extension required), named
  // slice_<axis>_<index>.png. `progress` (may be empty) gets the fraction
  // done. Returns the number of files written.
  int save_slices(std::string_view relative, slice::Axis axis, slice::SliceView view,
                  const ProgressFn& progress = {}) const;

  // The mesh of the current volume. Cost: one extraction (plus a min-cut
  // for kCut) of the whole volume.
  MeshResult extract(MeshFill rule) const;

  // The holes a minimum cut of the current volume closes (fill::find_holes
  // on a cut copy; a volume that is already filled gives its own), largest
  // first, at most `limit`. Cost: one min-cut of the whole volume.
  std::vector<fill::Hole> holes(std::size_t limit) const;

  // The path a save of `relative` would go to, checked as save_volume does
  // (no extension rule). For the server and tests.
  std::filesystem::path resolve_below_root(std::string_view relative) const;

 private:
  struct Applied {
    LogEntry entry;
    ops::UndoRecord record;  // lines as before the step (after undo: as after it)
  };
  void count_lines_locked(const ops::UndoRecord& record, int sign);

  mutable std::shared_mutex mutex_;
  volume::Volume volume_;
  Dims dims_;
  SessionOptions opts_;
  std::filesystem::path root_;
  std::vector<LogEntry> committed_;  // logged, beyond the undo depth
  std::vector<Applied> done_;        // oldest first
  std::vector<Applied> undone_;      // newest undone last
  std::int64_t counts_[3] = {0, 0, 0};
  float max_weight_ = 0;
  std::uint64_t revision_ = 0;
};

}  // namespace holefill::view
