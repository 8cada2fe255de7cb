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
// clients are serialised and the history stays consistent. revision() takes
// no lock, so it answers while a long change runs.
//
// Long work (extraction, the holes' minimum cut, diffusion) reports progress
// and can be cancelled through a Work: cancellation is cooperative, the
// session checks the flag at each progress report of the library and then
// throws Cancelled, leaving the volume and the history as they were.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <shared_mutex>
#include <string>
#include <string_view>
#include <vector>

#include "core/core.h"
#include "extract/extract.h"
#include "fill/fill.h"
#include "handles/handles.h"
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
  std::optional<LogEntry> redo_next{};           // the step redo() would reapply
  std::uint64_t revision = 0;                    // changes by every apply, undo and redo that changed voxels
  bool unsaved = false;                          // the volume differs from the last save (or the start)
};

// Long work was cancelled through its Work; nothing was changed.
class Cancelled : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// The caller's view of the session is out of date (undo/redo with an
// expected revision that is not the current one); nothing was changed.
class Conflict : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// A save would replace existing files and the caller did not allow it.
class Exists : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Progress and cancellation of one piece of long work. `progress` (may be
// empty) gets the library's stage names and fractions, from the library's
// threads (it must be thread-safe). Once `*cancel` is true the work stops at
// the next report with Cancelled.
struct Work {
  ProgressFn progress{};
  const std::atomic<bool>* cancel = nullptr;
};

// The voxel under the mouse.
struct Probe {
  int x = 0, y = 0, z = 0;
  std::array<double, 3> world_mm{};  // voxel centre, world millimetres
  volume::Element element{};
};

// Which mesh of the current volume the 3D view shows: with `reconstruct`,
// pipeline::reconstruct_volume on a copy with the default options (the
// volume's voxel size), the volume's evidence (volume::Evidence) included:
// the default recipe, the cut, handle removal, specks and shaped caps, i.e.
// the mesh `holefill reconstruct` writes when this volume is its merge
// (from the scans, or a file `merge` wrote). Otherwise the fill rule alone
// (extract.h): kCut the cut on a copy then VRIP's rule, kVrip, kNone.
struct MeshChoice {
  bool reconstruct = true;
  extract::Fill fill = extract::Fill::kCut;  // kCut, kVrip or kNone
  friend bool operator==(const MeshChoice&, const MeshChoice&) = default;
};
// Parses "reconstruct", "cut", "vrip", "none"; InputError naming `what` otherwise.
MeshChoice parse_mesh_choice(std::string_view text, std::string_view what);

struct MeshResult {
  Mesh mesh{};  // world metres
  holefill::mesh::TopologyReport report{};
  std::vector<std::array<std::uint32_t, 2>> boundary_edges{};  // edges in exactly one face (vertex pairs)
  double seconds = 0;                                          // extraction time
  std::vector<handles::RepairSite> handles_removed{};          // kReconstruct: the repairs applied, in order
  std::vector<handles::KeptHandle> handles_kept{};             // kReconstruct: the handles left, each with why
  std::uint64_t revision = 0;                                  // of the volume the mesh was made from
};

// The holes of the current volume (Session::holes).
struct HoleList {
  std::vector<fill::Hole> holes{};  // largest first, at most the limit asked for
  std::size_t total = 0;            // how many there are in all
  std::uint64_t revision = 0;       // of the volume they were found in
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

  // The number revision in summary() has now; no lock.
  std::uint64_t revision() const { return revision_.load(); }

  // Applies `step` (sweeps of a sweep operator, or one diffuse() of reach
  // step.sweeps) to its box (no box = whole volume), keeping the undo
  // record, and clears the redo history. A step that changes no voxel is
  // neither logged nor given an undo level (voxels_changed 0 says so; the
  // redo history stays). InputError for a box that is not wholly inside the
  // volume (it is refused, not clipped) or a step out of range (as ops).
  // Diffusion reports through `work` and may be cancelled (Cancelled).
  LogEntry apply(const ops::BoxedStep& step, const Work& work = {});
  // Undo the newest applied step / redo the newest undone one, returning
  // that step; nothing if there is none. With `expected_revision`: Conflict
  // unless the session's revision is that one (another client changed it).
  std::optional<LogEntry> undo(std::optional<std::uint64_t> expected_revision = {});
  std::optional<LogEntry> redo(std::optional<std::uint64_t> expected_revision = {});

  // The log as a recipe file (ops::format_recipe_file).
  std::string recipe() const;

  // Writes the volume (.hfv, atomically) to `relative` below the root and
  // marks it saved. A failed save leaves any old file intact. Exists if
  // the file exists and !overwrite; InputError for a path that is
  // absolute, has a '..' part, does not end in .hfv, or resolves (through
  // symbolic links) outside the root; IoError if it cannot be written.
  std::filesystem::path save_volume(std::string_view relative, bool overwrite = true);
  // Writes a PNG of every slice along `axis` in `view` (legend included,
  // as `holefill slice --all`) into folder `relative` below the root
  // (created if missing; same path rules, no extension required), named
  // slice_<axis>_<index>.png. Exists if the folder holds such a file for
  // this axis and !overwrite. `progress` (may be empty) gets the fraction
  // done. Returns the number of files written.
  int save_slices(std::string_view relative, slice::Axis axis, slice::SliceView view, const ProgressFn& progress = {},
                  bool overwrite = true) const;

  // The mesh of the current volume. Cost: one extraction (plus a min-cut
  // for kCut, the whole pipeline after the merge with `reconstruct`) of the
  // whole volume, on a copy for those two. InputError for kFan.
  MeshResult extract(MeshChoice choice, const Work& work = {}) const;

  // The holes a minimum cut of the current volume closes (fill::find_holes
  // on a cut copy; a volume that is already filled gives its own), largest
  // first, at most `limit`, and how many in all. Cost: one min-cut of the
  // whole volume.
  HoleList holes(std::size_t limit, const Work& work = {}) const;

  // The path a save of `relative` would go to, checked as save_volume does
  // (no extension rule). For the server and tests.
  std::filesystem::path resolve_below_root(std::string_view relative) const;

 private:
  struct Applied {
    LogEntry entry;
    ops::UndoRecord record;   // lines as before the step (after undo: as after it)
    std::uint64_t state = 0;  // names the volume this step leaves (unique per applied step)
  };
  void count_lines_locked(const ops::UndoRecord& record, int sign);
  void check_revision_locked(std::optional<std::uint64_t> expected, const char* what) const;
  std::uint64_t state_locked() const;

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
  std::atomic<std::uint64_t> revision_{0};
  std::uint64_t committed_state_ = 0;  // the state the committed_ steps leave
  std::uint64_t next_state_ = 1;
  std::uint64_t saved_state_ = 0;  // the state last saved (0: the volume as opened)
};

}  // namespace holefill::view
