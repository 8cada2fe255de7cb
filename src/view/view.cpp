#include "view/view.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <set>
#include <utility>

#include "extract/extract.h"
#include "fill/fill.h"
#include "pipeline/pipeline.h"
#include "render/render.h"

namespace holefill::view {

namespace fs = std::filesystem;

namespace {

// One click asks for one sweep; a request for more is capped so that no
// single request can keep the volume locked for minutes.
constexpr int kMaxSweepsPerApply = 64;

struct LineCounts {
  std::int64_t by_state[3] = {0, 0, 0};
  float max_weight = 0;
};

LineCounts count_line(const volume::EncodedLine& line, std::vector<volume::Element>& buffer) {
  LineCounts c;
  buffer.resize(static_cast<std::size_t>(line.voxel_count()));
  line.decode(buffer);
  for (const volume::Element& e : buffer) {
    ++c.by_state[static_cast<int>(e.state)];
    if (e.state == volume::State::kSeen) c.max_weight = std::max(c.max_weight, e.weight());
  }
  return c;
}

// Each line of a record once, at its first (oldest) entry: a record of
// several sweeps lists a line once per sweep that changed it.
std::vector<const ops::UndoRecord::Line*> first_entries(const ops::UndoRecord& record) {
  std::set<std::pair<int, int>> seen;
  std::vector<const ops::UndoRecord::Line*> lines;
  for (const auto& line : record.lines)
    if (seen.insert({line.y, line.z}).second) lines.push_back(&line);
  return lines;
}

// Built by appends: "'" + std::string(...) trips GCC 12's -Wrestrict.
std::string in_quotes(std::string_view text) {
  std::string quoted;
  quoted.reserve(text.size() + 2);
  quoted += '\'';
  quoted += text;
  quoted += '\'';
  return quoted;
}

// The library's progress reports, forwarded, are the cancellation points:
// an exception thrown from a report stops the library's work there (TBB
// carries it out of its tasks). A report of 1 is not one: a library may
// report 1 after it has written its result (ops::diffuse does).
ProgressFn checked(const Work& work) {
  if (!work.progress && !work.cancel) return {};
  return [work](std::string_view stage, double fraction) {
    if (work.progress) work.progress(stage, fraction);
    if (work.cancel && work.cancel->load() && fraction < 1) throw Cancelled("cancelled during " + std::string(stage));
  };
}

void throw_if_cancelled(const Work& work) {
  if (work.cancel && work.cancel->load()) throw Cancelled("cancelled before it started");
}

// Each box bound names its axis and the volume's range: "x1 70 is outside
// the volume's x 0..63".
void check_box_inside(const Box& box, Dims d) {
  const int lo[3] = {box.x0, box.y0, box.z0}, hi[3] = {box.x1, box.y1, box.z1}, n[3] = {d.x, d.y, d.z};
  for (int a = 0; a < 3; ++a) {
    const char axis = "xyz"[a];
    for (const auto& [name, value] : {std::pair{'0', lo[a]}, std::pair{'1', hi[a]}})
      if (value < 0 || value >= n[a])
        throw InputError(std::string("box: ") + axis + name + " " + std::to_string(value) +
                         " is outside the volume's " + axis + " 0.." + std::to_string(n[a] - 1) +
                         " (boxes are refused, not clipped)");
  }
}

}  // namespace

MeshChoice parse_mesh_choice(std::string_view text, std::string_view what) {
  if (text == "reconstruct") return {};
  for (const extract::Fill f : {extract::Fill::kNone, extract::Fill::kVrip, extract::Fill::kCut})
    if (text == extract::name(f)) return {.reconstruct = false, .fill = f};
  throw InputError(std::string(what) + ": " + in_quotes(text) + " is not one of none, vrip, cut, reconstruct");
}

Session::Session(volume::Volume volume, SessionOptions opts)
    : volume_(std::move(volume)), dims_(volume_.dims()), opts_(std::move(opts)) {
  if (opts_.max_history < 1)
    throw InputError("view: max_history " + std::to_string(opts_.max_history) + " is not >= 1");
  std::error_code ec;
  root_ = fs::canonical(opts_.root, ec);
  if (ec || !fs::is_directory(root_))
    throw InputError("view: root " + in_quotes(opts_.root.string()) + " is not an existing folder");
  const volume::VolumeStats stats = volume::volume_stats(volume_);
  counts_[0] = stats.empty;
  counts_[1] = stats.unseen;
  counts_[2] = stats.seen;
  max_weight_ = slice::max_weight(volume_);
}

Summary Session::summary() const {
  std::shared_lock lock(mutex_);
  Summary s;
  s.dims = dims_;
  s.voxel_size_m = volume_.voxel_size_m();
  s.origin_m = volume_.origin_m();
  s.empty = counts_[0];
  s.unseen = counts_[1];
  s.seen = counts_[2];
  s.max_weight = max_weight_;
  s.log = committed_;
  for (const Applied& a : done_) s.log.push_back(a.entry);
  s.undo_depth = static_cast<int>(done_.size());
  s.redo_depth = static_cast<int>(undone_.size());
  if (!undone_.empty()) s.redo_next = undone_.back().entry;
  s.revision = revision_;
  s.unsaved = state_locked() != saved_state_;
  return s;
}

std::vector<std::uint8_t> Session::slice_png(slice::Axis axis, int index, slice::SliceView view) const {
  std::shared_lock lock(mutex_);
  const render::Image image = slice::render_slice(
      volume_, axis, index, view, {.scale = 1, .max_weight = max_weight_ > 0 ? max_weight_ : 1.0f, .legend = false});
  lock.unlock();
  // Served once and thrown away: speed over size (measured on the dragon's
  // z slice, 717 x 473: 35 ms to 8 ms, 8 to 10 KB).
  return render::encode_png(image, {.fast = true});
}

Probe Session::probe(int x, int y, int z) const {
  if (!Box::of(dims_).contains(x, y, z))
    throw InputError("voxel (" + std::to_string(x) + ", " + std::to_string(y) + ", " + std::to_string(z) +
                     ") is outside the volume (" + std::to_string(dims_.x) + "x" + std::to_string(dims_.y) + "x" +
                     std::to_string(dims_.z) + ")");
  std::shared_lock lock(mutex_);
  Probe p{x, y, z, {}, volume_.encoded_line(y, z).at(x)};
  const int index[3] = {x, y, z};
  for (int a = 0; a < 3; ++a) p.world_mm[a] = (volume_.origin_m()[a] + volume_.voxel_size_m() * index[a]) * 1e3;
  return p;
}

void Session::count_lines_locked(const ops::UndoRecord& record, int sign) {
  std::vector<volume::Element> buffer;
  for (const ops::UndoRecord::Line* line : first_entries(record)) {
    const LineCounts c = count_line(volume_.encoded_line(line->y, line->z), buffer);
    for (int s = 0; s < 3; ++s) counts_[s] += sign * c.by_state[s];
    if (sign > 0) max_weight_ = std::max(max_weight_, c.max_weight);
  }
}

std::uint64_t Session::state_locked() const { return done_.empty() ? committed_state_ : done_.back().state; }

void Session::check_revision_locked(std::optional<std::uint64_t> expected, const char* what) const {
  if (expected && *expected != revision_)
    throw Conflict(std::string(what) + " refused: the volume is at version " + std::to_string(revision_) + ", not " +
                   std::to_string(*expected) + " (another tab changed it); look again, then " + what);
}

LogEntry Session::apply(const ops::BoxedStep& step, const Work& work) {
  const std::string name(ops::operator_name(step.step.op));
  const int limit = ops::is_diffusion(step.step.op) ? ops::kMaxDiffuseReach : kMaxSweepsPerApply;
  if (step.step.sweeps < 1 || step.step.sweeps > limit)
    throw InputError(name + ": " + (ops::is_diffusion(step.step.op) ? "reach " : "sweeps ") +
                     std::to_string(step.step.sweeps) + " not in [1, " + std::to_string(limit) + "]");
  LogEntry entry{step, 0};
  if (step.box) {
    if (step.box->is_empty()) throw InputError("box: a lower bound is above its upper bound");
    check_box_inside(*step.box, dims_);
  }

  std::unique_lock lock(mutex_);
  throw_if_cancelled(work);
  // A cancellation (checked(work) throwing) leaves the volume as it was:
  // apply_step undoes the sweeps it made, and a solve writes only after its
  // last report.
  ops::StepResult r = ops::apply_step(volume_, step.step,
                                      {.box = entry.step.box,
                                       .expand_tolerance_deg = opts_.expand_tolerance_deg,
                                       .threads = opts_.threads,
                                       .progress = checked(work),
                                       .keep_undo = true});
  entry.voxels_changed = r.voxels_changed;
  ops::UndoRecord record = std::move(r.undo);
  if (entry.voxels_changed == 0) return entry;  // nothing to undo: no level, the redo history stays
  // The counts change by (new lines - old lines): the old ones are in the
  // record, the new ones in the volume.
  std::vector<volume::Element> buffer;
  for (const ops::UndoRecord::Line* line : first_entries(record)) {
    const LineCounts c = count_line(line->old_line, buffer);
    for (int s = 0; s < 3; ++s) counts_[s] -= c.by_state[s];
  }
  count_lines_locked(record, +1);

  done_.push_back({entry, std::move(record), next_state_++});
  undone_.clear();
  if (static_cast<int>(done_.size()) > opts_.max_history) {
    committed_.push_back(done_.front().entry);
    committed_state_ = done_.front().state;
    done_.erase(done_.begin());
  }
  ++revision_;
  return entry;
}

// Exchanging a record's lines with the volume's swaps "before" and "after":
// undone newest entry first, the record then holds what redo needs, and
// redone oldest first it holds what undo needs again.
std::optional<LogEntry> Session::undo(std::optional<std::uint64_t> expected_revision) {
  std::unique_lock lock(mutex_);
  check_revision_locked(expected_revision, "undo");
  if (done_.empty()) return std::nullopt;
  Applied applied = std::move(done_.back());
  done_.pop_back();
  count_lines_locked(applied.record, -1);
  for (auto it = applied.record.lines.rbegin(); it != applied.record.lines.rend(); ++it)
    volume_.exchange_line(it->y, it->z, it->old_line);
  count_lines_locked(applied.record, +1);
  const LogEntry entry = applied.entry;
  undone_.push_back(std::move(applied));
  ++revision_;
  return entry;
}

std::optional<LogEntry> Session::redo(std::optional<std::uint64_t> expected_revision) {
  std::unique_lock lock(mutex_);
  check_revision_locked(expected_revision, "redo");
  if (undone_.empty()) return std::nullopt;
  Applied applied = std::move(undone_.back());
  undone_.pop_back();
  count_lines_locked(applied.record, -1);
  for (auto& line : applied.record.lines) volume_.exchange_line(line.y, line.z, line.old_line);
  count_lines_locked(applied.record, +1);
  const LogEntry entry = applied.entry;
  done_.push_back(std::move(applied));
  ++revision_;
  return entry;
}

std::string Session::recipe() const {
  const Summary s = summary();
  std::vector<ops::BoxedStep> steps;
  for (const LogEntry& e : s.log) steps.push_back(e.step);
  return ops::format_recipe_file(steps);
}

fs::path Session::resolve_below_root(std::string_view relative) const {
  const std::string shown = in_quotes(relative);
  if (relative.empty()) throw InputError("path is empty");
  if (relative.find('\0') != std::string_view::npos) throw InputError("path holds a NUL byte");
  const fs::path rel{std::string(relative)};
  if (rel.has_root_path())
    throw InputError("path " + shown + " is absolute; give a path below the folder the viewer was started in");
  for (const fs::path& part : rel)
    if (part == "..") throw InputError("path " + shown + " has a '..' part; give a path below the start folder");
  std::error_code ec;
  fs::path resolved = fs::weakly_canonical(root_ / rel, ec);
  if (ec) throw IoError("path " + shown + ": " + ec.message());
  // Compare part by part: "/a/bc" is not below "/a/b".
  const auto [r, p] = std::mismatch(root_.begin(), root_.end(), resolved.begin(), resolved.end());
  if (r != root_.end())
    throw InputError("path " + shown + " resolves outside the start folder (through a symbolic link)");
  if (p == resolved.end()) throw InputError("path " + shown + " is the start folder itself");
  return resolved;
}

fs::path Session::save_volume(std::string_view relative, bool overwrite) {
  fs::path target = resolve_below_root(relative);
  if (target.extension() != ".hfv") throw InputError("path " + in_quotes(relative) + " does not end in .hfv");
  if (!overwrite && fs::exists(target)) throw Exists(in_quotes(relative) + " exists");
  // Exclusive: the saved state must be the one written.
  std::unique_lock lock(mutex_);
  volume::write_volume(volume_, target);
  saved_state_ = state_locked();
  return target;
}

int Session::save_slices(std::string_view relative, slice::Axis axis, slice::SliceView view, const ProgressFn& progress,
                         bool overwrite) const {
  const fs::path folder = resolve_below_root(relative);
  std::error_code ec;
  if (!overwrite && fs::is_directory(folder, ec)) {
    const std::string prefix = std::string("slice_") + slice::axis_name(axis) + "_";
    for (const fs::directory_entry& e : fs::directory_iterator(folder, ec))
      if (e.path().filename().string().starts_with(prefix))
        throw Exists(in_quotes(relative) + " holds slices along " + slice::axis_name(axis) + " already");
  }
  fs::create_directories(folder, ec);
  if (ec || !fs::is_directory(folder))
    throw IoError("folder " + in_quotes(relative) + " cannot be created: " + (ec ? ec.message() : "not a folder"));
  std::shared_lock lock(mutex_);
  const int count = slice::slice_count(dims_, axis);
  const float max_w = max_weight_ > 0 ? max_weight_ : 1.0f;
  for (int i = 0; i < count; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "slice_%c_%05d.png", slice::axis_name(axis), i);
    render::write_png(slice::render_slice(volume_, axis, i, view, {.max_weight = max_w}), folder / name);
    if (progress) progress("slices", static_cast<double>(i + 1) / count);
  }
  return count;
}

HoleList Session::holes(std::size_t limit, const Work& work) const {
  std::shared_lock lock(mutex_);
  volume::Volume copy = volume_;
  HoleList list{.revision = revision_};
  lock.unlock();
  throw_if_cancelled(work);
  fill::fill_mincut(copy, {.threads = opts_.threads, .progress = checked(work)});
  list.holes = fill::find_holes(copy);
  list.total = list.holes.size();
  if (list.holes.size() > limit) list.holes.resize(limit);
  return list;
}

MeshResult Session::extract(MeshChoice choice, const Work& work) const {
  if (!choice.reconstruct && choice.fill == extract::Fill::kFan)
    throw InputError("mesh: the fan filler closes a mesh, not a volume: choose reconstruct, cut, vrip or none");
  const auto start = std::chrono::steady_clock::now();
  MeshResult result;
  const ProgressFn progress = checked(work);
  throw_if_cancelled(work);
  if (choice.reconstruct || choice.fill == extract::Fill::kCut) {
    std::shared_lock lock(mutex_);
    volume::Volume copy = volume_;
    result.revision = revision_;
    lock.unlock();
    if (!choice.reconstruct) {
      fill::fill_mincut(copy, {.threads = opts_.threads, .progress = progress});
      result.mesh =
          extract::extract_mesh(copy, {.fill = extract::Fill::kVrip, .threads = opts_.threads, .progress = progress});
      result.report = mesh::topology_report(result.mesh);
    } else {
      // Named, not a temporary: GCC 12 warns (wrongly) of an uninitialised
      // std::function in a designated-initialiser temporary here.
      pipeline::ReconstructOptions options;
      options.voxel_size_m = copy.voxel_size_m();
      options.handles.explain_kept = true;  // the page lists the handles kept, with why
      options.threads = opts_.threads;
      options.max_memory_bytes = default_memory_limit_bytes();
      options.progress = progress;
      pipeline::ReconstructResult r = pipeline::reconstruct_volume(std::move(copy), options);
      result.mesh = std::move(r.mesh);
      result.report = r.report;
      if (r.handles) {
        result.handles_removed = r.handles->applied;
        result.handles_kept = r.handles->kept;
      }
    }
  } else {
    std::shared_lock lock(mutex_);
    result.revision = revision_;
    result.mesh = extract::extract_mesh(volume_, {.fill = choice.fill, .threads = opts_.threads, .progress = progress});
    lock.unlock();
    result.report = mesh::topology_report(result.mesh);
  }
  // Boundary edges: undirected edges used by exactly one face.
  std::vector<std::array<std::uint32_t, 2>> edges;
  edges.reserve(result.mesh.triangles.size() * 3);
  for (const auto& t : result.mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      edges.push_back({std::min(a, b), std::max(a, b)});
    }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) result.boundary_edges.push_back(edges[i]);
    i = j;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace holefill::view
