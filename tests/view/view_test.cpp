// The viewer's session without HTTP: undo/redo restore exact lines, counts
// follow every change, the exported recipe replays byte for byte, saves
// stay below the root, and concurrent clients cannot corrupt the history.
#include "view/view.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "pipeline/pipeline.h"
#include "synth/synth.h"
#include "volume/temp_dir.h"

namespace holefill::view {
namespace {

namespace fs = std::filesystem;

volume::Volume torus() {
  // Four views leave UNSEEN pockets next to EMPTY space: erode has work.
  return synth::synthesize({.shape = shapes::Kind::kTorus, .voxel = 0.08f, .views = 4});
}

bool same_lines(const volume::Volume& a, const volume::Volume& b) {
  if (a.dims() != b.dims()) return false;
  for (int z = 0; z < a.dims().z; ++z)
    for (int y = 0; y < a.dims().y; ++y)
      if (!(a.encoded_line(y, z) == b.encoded_line(y, z))) return false;
  return true;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct Root {
  test::TempDir dir;
  fs::path path() const { return (dir / "x").parent_path(); }
};

void expect_counts(const Summary& s, const volume::Volume& v) {
  const volume::VolumeStats stats = volume::volume_stats(v);
  EXPECT_EQ(s.empty, stats.empty);
  EXPECT_EQ(s.unseen, stats.unseen);
  EXPECT_EQ(s.seen, stats.seen);
}

const Box kBox{5, 30, 4, 36, 0, 17};

TEST(ViewSession, UndoRestoresAndRedoReappliesExactLines) {
  Root root;
  const volume::Volume original = torus();
  Session session(original, {.root = root.path()});
  const std::vector<ops::BoxedStep> steps = {{{ops::Operator::kErode, 2}, kBox},
                                             {{ops::Operator::kDilate, 1}, std::nullopt},
                                             {{ops::Operator::kExpand, 1}, kBox}};
  std::int64_t changed = 0;
  for (const auto& s : steps) changed += session.apply(s).voxels_changed;
  EXPECT_GT(changed, 0);
  volume::Volume expected = original;
  ops::apply_recipe(expected, std::span<const ops::BoxedStep>(steps));

  const fs::path after = root.dir / "after.hfv";
  session.save_volume("after.hfv");
  EXPECT_TRUE(same_lines(volume::read_volume(after), expected));
  expect_counts(session.summary(), expected);

  for (int i = 0; i < 3; ++i) EXPECT_TRUE(session.undo());
  EXPECT_FALSE(session.undo());
  session.save_volume("undone.hfv");
  EXPECT_TRUE(same_lines(volume::read_volume(root.dir / "undone.hfv"), original));
  expect_counts(session.summary(), original);
  EXPECT_EQ(session.summary().redo_depth, 3);

  for (int i = 0; i < 3; ++i) EXPECT_TRUE(session.redo());
  EXPECT_FALSE(session.redo());
  session.save_volume("redone.hfv");
  EXPECT_EQ(read_bytes(root.dir / "redone.hfv"), read_bytes(after));
  expect_counts(session.summary(), expected);
}

TEST(ViewSession, ExportedRecipeReplaysToByteIdenticalVolume) {
  Root root;
  const volume::Volume original = torus();
  Session session(original, {.root = root.path()});
  session.apply({{ops::Operator::kErode, 1}, kBox});
  session.apply({{ops::Operator::kDilate, 1}, Box{0, 42, 3, 20, 2, 9}});
  session.apply({{ops::Operator::kErodeAll, 1}, std::nullopt});
  session.apply({{ops::Operator::kDiffuse, 2}, kBox});
  session.undo();  // the diffuse step is not in the log any more
  const std::string recipe = session.recipe();
  EXPECT_NE(recipe.find("erode:1 box=5:30,4:36,0:17\n"), std::string::npos) << recipe;
  EXPECT_NE(recipe.find("dilate:1 box=0:42,3:20,2:9\n"), std::string::npos) << recipe;
  EXPECT_EQ(recipe.find("diffuse"), std::string::npos) << recipe;

  volume::Volume replay = original;
  ops::apply_recipe(replay, std::span<const ops::BoxedStep>(ops::parse_recipe_file(recipe, "recipe")));
  volume::write_volume(replay, root.dir / "replay.hfv");
  session.save_volume("session.hfv");
  EXPECT_EQ(read_bytes(root.dir / "replay.hfv"), read_bytes(root.dir / "session.hfv"));
}

TEST(ViewSession, ApplyAfterUndoDropsTheRedoHistory) {
  Root root;
  Session session(torus(), {.root = root.path()});
  session.apply({{ops::Operator::kErode, 1}, std::nullopt});
  session.undo();
  EXPECT_EQ(session.summary().redo_depth, 1);
  session.apply({{ops::Operator::kDilate, 1}, std::nullopt});
  EXPECT_EQ(session.summary().redo_depth, 0);
  EXPECT_FALSE(session.redo());
  ASSERT_EQ(session.summary().log.size(), 1u);
  EXPECT_EQ(session.summary().log[0].step.step.op, ops::Operator::kDilate);
}

TEST(ViewSession, StepsBeyondTheHistoryDepthStayInTheLog) {
  Root root;
  const volume::Volume original = torus();
  Session session(original, {.root = root.path(), .max_history = 2});
  for (int i = 0; i < 3; ++i) session.apply({{ops::Operator::kErode, 1}, std::nullopt});
  EXPECT_EQ(session.summary().undo_depth, 2);
  EXPECT_TRUE(session.undo());
  EXPECT_TRUE(session.undo());
  EXPECT_FALSE(session.undo());
  const Summary s = session.summary();
  ASSERT_EQ(s.log.size(), 1u);  // the committed first step
  volume::Volume one = original;
  ops::sweep(one, ops::Operator::kErode);
  expect_counts(s, one);
}

TEST(ViewSession, BadStepsAreRefusedAndChangeNothing) {
  Root root;
  Session session(torus(), {.root = root.path()});
  EXPECT_THROW(session.apply({{ops::Operator::kErode, 1}, Box{100, 200, 0, 1, 0, 1}}), InputError);
  // Partly outside: refused too, not clipped, and the message names the bound.
  const Dims d = session.dims();
  try {
    session.apply({{ops::Operator::kErode, 1}, Box{0, d.x, 0, 1, 0, 1}});
    ADD_FAILURE() << "a box past the volume's last x was applied";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("x1 " + std::to_string(d.x) + " is outside the volume's x 0.."),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(session.apply({{ops::Operator::kErode, 1}, Box{-1, 3, 0, 1, 0, 1}}), InputError);
  EXPECT_THROW(session.apply({{ops::Operator::kErode, 0}, std::nullopt}), InputError);
  EXPECT_THROW(session.apply({{ops::Operator::kErode, 65}, std::nullopt}), InputError);
  EXPECT_THROW(session.apply({{ops::Operator::kDiffuse, ops::kMaxDiffuseReach + 1}, std::nullopt}), InputError);
  EXPECT_EQ(session.summary().revision, 0u);
  EXPECT_TRUE(session.summary().log.empty());
}

TEST(ViewSession, SlicesAndProbes) {
  Root root;
  const volume::Volume v = torus();
  Session session(v, {.root = root.path()});
  const Dims d = v.dims();
  for (slice::Axis axis : {slice::Axis::kX, slice::Axis::kY, slice::Axis::kZ}) {
    const std::vector<std::uint8_t> png = session.slice_png(axis, 3, slice::SliceView::kDistance);
    ASSERT_GT(png.size(), 24u);
    EXPECT_EQ(png[1], 'P');
    EXPECT_EQ(png[2], 'N');
    // IHDR width and height: one pixel a voxel.
    auto be32 = [&](int at) { return (png[at] << 24) | (png[at + 1] << 16) | (png[at + 2] << 8) | png[at + 3]; };
    const slice::SliceLayout layout = slice::slice_layout(d, axis, {.scale = 1, .legend = false});
    EXPECT_EQ(be32(16), layout.width_voxels);
    EXPECT_EQ(be32(20), layout.height_voxels);
  }
  EXPECT_THROW(session.slice_png(slice::Axis::kZ, d.z, slice::SliceView::kTypes), InputError);
  EXPECT_THROW(session.slice_png(slice::Axis::kX, -1, slice::SliceView::kTypes), InputError);

  std::vector<volume::Element> line(static_cast<std::size_t>(d.x));
  v.read_line(d.y / 2, d.z / 2, line);
  for (int x = 0; x < d.x; ++x) {
    const Probe p = session.probe(x, d.y / 2, d.z / 2);
    EXPECT_EQ(p.element, line[x]) << x;
    EXPECT_NEAR(p.world_mm[0], (v.origin_m()[0] + v.voxel_size_m() * x) * 1e3, 1e-6);
  }
  EXPECT_THROW(session.probe(d.x, 0, 0), InputError);
  EXPECT_THROW(session.probe(0, -1, 0), InputError);
}

TEST(ViewSession, SavesStayBelowTheRoot) {
  Root root;
  test::TempDir outside;
  Session session(torus(), {.root = root.path()});
  EXPECT_THROW(session.save_volume((outside / "a.hfv").string()), InputError);  // absolute
  EXPECT_THROW(session.save_volume("../a.hfv"), InputError);
  EXPECT_THROW(session.save_volume("sub/../../a.hfv"), InputError);
  EXPECT_THROW(session.save_volume("a.txt"), InputError);
  EXPECT_THROW(session.save_volume(""), InputError);
  EXPECT_THROW(session.save_slices(".", slice::Axis::kZ, slice::SliceView::kTypes), InputError);
  // A link inside the root that leads out of it.
  fs::create_directory_symlink((outside / "x").parent_path(), root.dir / "escape");
  EXPECT_THROW(session.save_volume("escape/a.hfv"), InputError);
  EXPECT_THROW(session.save_slices("escape/slices", slice::Axis::kZ, slice::SliceView::kTypes), InputError);
  EXPECT_FALSE(fs::exists(outside / "a.hfv"));
  EXPECT_FALSE(fs::exists(outside / "slices"));
  // A file link that leads out of it.
  { std::ofstream(outside / "victim.hfv") << "old"; }
  fs::create_symlink(outside / "victim.hfv", root.dir / "victim.hfv");
  EXPECT_THROW(session.save_volume("victim.hfv"), InputError);
  EXPECT_EQ(read_bytes(outside / "victim.hfv"), "old");
  // A save that fails (its folder is missing) leaves the old file alone.
  session.save_volume("keep.hfv");
  const std::string kept = read_bytes(root.dir / "keep.hfv");
  session.apply({{ops::Operator::kErode, 1}, std::nullopt});
  EXPECT_THROW(session.save_volume("missing/keep.hfv"), IoError);
  EXPECT_EQ(read_bytes(root.dir / "keep.hfv"), kept);
  // Links that stay inside are fine.
  fs::create_directory(root.dir / "real");
  fs::create_directory_symlink(root.dir / "real", root.dir / "alias");
  session.save_volume("alias/b.hfv");
  EXPECT_TRUE(fs::exists(root.dir / "real" / "b.hfv"));
}

TEST(ViewSession, SavesEverySliceOfAnAxis) {
  Root root;
  const volume::Volume v = torus();
  Session session(v, {.root = root.path()});
  double last = 0;
  const int n = session.save_slices("out/slices", slice::Axis::kY, slice::SliceView::kWeights,
                                    [&](std::string_view, double f) { last = f; });
  EXPECT_EQ(n, v.dims().y);
  EXPECT_EQ(last, 1.0);
  int files = 0;
  for (const auto& e : fs::directory_iterator(root.dir / "out" / "slices")) files += e.path().extension() == ".png";
  EXPECT_EQ(files, v.dims().y);
  EXPECT_TRUE(fs::exists(root.dir / "out" / "slices" / "slice_y_00000.png"));
}

TEST(ViewSession, ConcurrentClientsAreSerialised) {
  Root root;
  const volume::Volume original = torus();
  Session session(original, {.root = root.path()});
  std::vector<std::thread> clients;
  for (int t = 0; t < 4; ++t)
    clients.emplace_back([&session, t] {
      const ops::Operator op = t % 2 ? ops::Operator::kDilate : ops::Operator::kErode;
      for (int i = 0; i < 10; ++i) {
        session.apply({{op, 1}, t < 2 ? std::optional<Box>(kBox) : std::nullopt});
        (void)session.slice_png(slice::Axis::kZ, 5, slice::SliceView::kTypes);
        if (i % 3 == 2) session.undo();
        (void)session.summary();
      }
    });
  for (auto& c : clients) c.join();
  // Whatever the interleaving, the log replays to the volume and undoing
  // everything gives the original back.
  const Summary s = session.summary();
  EXPECT_EQ(s.log.size(), 4u * (10 - 3));
  std::vector<ops::BoxedStep> steps;
  for (const LogEntry& e : s.log) steps.push_back(e.step);
  volume::Volume replay = original;
  ops::apply_recipe(replay, std::span<const ops::BoxedStep>(steps));
  session.save_volume("now.hfv");
  EXPECT_TRUE(same_lines(volume::read_volume(root.dir / "now.hfv"), replay));
  expect_counts(s, replay);
  while (session.undo()) {
  }
  session.save_volume("undone.hfv");
  EXPECT_TRUE(same_lines(volume::read_volume(root.dir / "undone.hfv"), original));
}

TEST(ViewSession, MeshesWithTopologyAndBoundaryEdges) {
  Root root;
  Session session(torus(), {.root = root.path()});
  const MeshResult vrip = session.extract({.reconstruct = false, .fill = extract::Fill::kVrip});
  EXPECT_TRUE(vrip.report.is_closed);
  EXPECT_EQ(vrip.report.genus, 1);
  EXPECT_TRUE(vrip.boundary_edges.empty());
  const MeshResult open = session.extract({.reconstruct = false, .fill = extract::Fill::kNone});
  EXPECT_FALSE(open.report.is_closed);
  EXPECT_EQ(open.boundary_edges.size(), open.report.boundary_edges);
  EXPECT_GT(open.boundary_edges.size(), 0u);
  const MeshResult cut = session.extract({.reconstruct = false, .fill = extract::Fill::kCut});
  EXPECT_TRUE(cut.report.is_closed);
  EXPECT_EQ(parse_mesh_choice("cut", "fill"), (MeshChoice{.reconstruct = false, .fill = extract::Fill::kCut}));
  EXPECT_THROW(parse_mesh_choice("fan", "fill"), InputError);
}

TEST(ViewSession, RootMustBeAFolder) {
  Root root;
  EXPECT_THROW(Session(torus(), {.root = root.dir / "missing"}), InputError);
  EXPECT_THROW(Session(torus(), {.root = root.path(), .max_history = 0}), InputError);
}

TEST(ViewSession, StepsThatChangeNothingTakeNoUndoLevel) {
  Root root;
  Session session(torus(), {.root = root.path()});
  // Erode to a fixed point: a sweep then changes nothing.
  session.apply({{ops::Operator::kErode, 1}, kBox});
  session.undo();
  const Summary before = session.summary();
  ASSERT_EQ(before.redo_depth, 1);
  const Box empty_space{0, 0, 0, 0, 0, 0};  // a corner: all EMPTY, nothing to erode
  const LogEntry e = session.apply({{ops::Operator::kErode, 1}, empty_space});
  EXPECT_EQ(e.voxels_changed, 0);
  const Summary after = session.summary();
  EXPECT_EQ(after.revision, before.revision);
  EXPECT_EQ(after.undo_depth, 0);
  EXPECT_TRUE(after.log.empty());
  EXPECT_EQ(after.redo_depth, 1);  // the redo history stays
}

TEST(ViewSession, UndoAndRedoNameTheirStepAndRefuseAStaleRevision) {
  Root root;
  Session session(torus(), {.root = root.path()});
  session.apply({{ops::Operator::kErode, 1}, kBox});
  session.apply({{ops::Operator::kDilate, 1}, std::nullopt});
  const std::uint64_t seen = session.revision();
  EXPECT_THROW(session.undo(seen - 1), Conflict);  // a client that has not seen the dilate
  EXPECT_EQ(session.summary().undo_depth, 2);
  const std::optional<LogEntry> undone = session.undo(seen);
  ASSERT_TRUE(undone);
  EXPECT_EQ(undone->step.step.op, ops::Operator::kDilate);
  ASSERT_TRUE(session.summary().redo_next);
  EXPECT_EQ(session.summary().redo_next->step.step.op, ops::Operator::kDilate);
  const std::optional<LogEntry> redone = session.redo();
  ASSERT_TRUE(redone);
  EXPECT_EQ(redone->step.step.op, ops::Operator::kDilate);
  EXPECT_FALSE(session.redo());
}

TEST(ViewSession, UnsavedFollowsTheHistoryAndSavesAskBeforeReplacing) {
  Root root;
  Session session(torus(), {.root = root.path()});
  EXPECT_FALSE(session.summary().unsaved);
  session.apply({{ops::Operator::kErode, 1}, kBox});
  EXPECT_TRUE(session.summary().unsaved);
  session.undo();
  EXPECT_FALSE(session.summary().unsaved);  // back to the volume as opened
  session.redo();
  session.save_volume("a.hfv", false);
  EXPECT_FALSE(session.summary().unsaved);
  const std::string saved = read_bytes(root.dir / "a.hfv");
  session.apply({{ops::Operator::kDilate, 1}, std::nullopt});
  EXPECT_TRUE(session.summary().unsaved);
  EXPECT_THROW(session.save_volume("a.hfv", false), Exists);
  EXPECT_EQ(read_bytes(root.dir / "a.hfv"), saved);
  EXPECT_TRUE(session.summary().unsaved);
  session.save_volume("a.hfv", true);
  EXPECT_NE(read_bytes(root.dir / "a.hfv"), saved);
  session.save_slices("s", slice::Axis::kZ, slice::SliceView::kTypes, {}, false);
  EXPECT_THROW(session.save_slices("s", slice::Axis::kZ, slice::SliceView::kTypes, {}, false), Exists);
  EXPECT_NO_THROW(session.save_slices("s", slice::Axis::kX, slice::SliceView::kTypes, {}, false));  // other names
}

// The flag is raised from inside the work (at its first report at or past
// `at` of `stage`), so each case stops in the middle, not before it starts.
struct CancelAt {
  std::string stage;
  double at = 0;
  std::atomic<bool> flag{false};
  int reports_after = 0;
  Work work() {
    return {.progress =
                [this](std::string_view s, double f) {
                  if (flag) ++reports_after;
                  if (s == stage && f >= at) flag = true;
                },
            .cancel = &flag};
  }
};

TEST(ViewSession, LongWorkIsCancelledInTheMiddleAndChangesNothing) {
  Root root;
  const volume::Volume original = torus();
  Session session(original, {.root = root.path()});
  {
    CancelAt c{"diffuse", 0.2};
    EXPECT_THROW(session.apply({{ops::Operator::kDiffuse, 4}, std::nullopt}, c.work()), Cancelled);
    EXPECT_EQ(c.reports_after, 0);
  }
  {
    CancelAt c{"min-cut", 0.05};
    EXPECT_THROW(session.holes(100, c.work()), Cancelled);
  }
  for (MeshChoice fill : {MeshChoice{.reconstruct = false, .fill = extract::Fill::kCut}, MeshChoice{}}) {
    CancelAt c{"min-cut", 0};
    EXPECT_THROW(session.extract(fill, c.work()), Cancelled);
  }
  // Marching cubes reports only as slabs finish (maybe only at the end, on
  // a small volume): a flag raised before is honoured at the start.
  const std::atomic<bool> raised{true};
  EXPECT_THROW(session.extract({.reconstruct = false, .fill = extract::Fill::kVrip}, {.cancel = &raised}), Cancelled);
  const Summary s = session.summary();
  EXPECT_EQ(s.revision, 0u);
  EXPECT_TRUE(s.log.empty());
  EXPECT_FALSE(s.unsaved);
  session.save_volume("after.hfv");
  volume::write_volume(original, root.dir / "original.hfv");
  EXPECT_EQ(read_bytes(root.dir / "after.hfv"), read_bytes(root.dir / "original.hfv"));
  // Uncancelled, the same work runs.
  std::atomic<bool> never{false};
  EXPECT_GT(session.apply({{ops::Operator::kDiffuse, 4}, std::nullopt}, {.cancel = &never}).voxels_changed, 0);
}

TEST(ViewSession, ReconstructMeshIsThePipelinesOnTheCurrentVolume) {
  Root root;
  volume::Volume v = torus();
  Session session(v, {.root = root.path()});
  session.apply({{ops::Operator::kErode, 1}, kBox});
  ops::sweep(v, ops::Operator::kErode, {.box = kBox});
  const MeshResult m = session.extract(MeshChoice{});
  const pipeline::ReconstructResult r = pipeline::reconstruct_volume(v, {.voxel_size_m = v.voxel_size_m()});
  EXPECT_EQ(m.report.genus, r.report.genus);
  EXPECT_EQ(m.report.components, r.report.components);
  EXPECT_EQ(m.mesh.positions.size(), r.mesh.positions.size());
  EXPECT_EQ(m.mesh.triangles, r.mesh.triangles);
  ASSERT_TRUE(r.handles);
  EXPECT_EQ(m.handles_removed.size(), r.handles->applied.size());
  EXPECT_EQ(m.handles_kept.size(), r.handles->kept.size());
  EXPECT_EQ(m.revision, session.revision());
}

}  // namespace
}  // namespace holefill::view
