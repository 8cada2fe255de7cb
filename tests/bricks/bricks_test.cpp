// The campaign in bricks against the one-process pipeline: a statue on a
// turntable, scanned with misaligned poses, merged in 1, 3 and 8 bricks run
// in any order, must give the one-process volume voxel for voxel and its
// mesh vertex for vertex.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bricks/bricks.h"
#include "pipeline/synthetic_scans.h"

namespace holefill::bricks {
namespace {

using pipeline::testing::TempDir;

// A statue on a turntable, 12 views, poses misaligned (so that the
// alignment moves them), about 9 cm tall.
pipeline::testing::WrittenScans statue_scans(const std::filesystem::path& dir) {
  const float scale = pipeline::testing::scale_for_size(shapes::Kind::kStatue, 0.09f);
  const pipeline::testing::Scene scene{.shape = {.kind = shapes::Kind::kStatue, .scale = scale}};
  return pipeline::testing::write_scene_scans(scene,
                                              {.mesh_voxel_m = 0.0007f,
                                               .views = 12,
                                               .spacing_m = 0.0008f,
                                               .misalign_translation_m = 0.0004f,
                                               .misalign_rotation_rad = 0.004f,
                                               .turntable_height_m = 0.0f,
                                               .elevation_deg = 20},
                                              dir);
}

pipeline::ReconstructOptions options() {
  pipeline::ReconstructOptions opts;
  opts.voxel_size_m = 0.0012;
  opts.keep_volume = true;
  return opts;
}

// Runs the bricks here, last first: a brick depends on nothing but the plan.
RunBricks in_process() {
  return [](const std::filesystem::path& plan_path, std::span<const std::filesystem::path> outputs) {
    const Plan plan = read_plan(plan_path);
    for (std::size_t b = outputs.size(); b-- > 0;) merge_brick(plan, b, outputs[b]);
  };
}

void expect_same_volume(const volume::Volume& a, const volume::Volume& b, const std::string& what) {
  ASSERT_EQ(a.dims(), b.dims()) << what;
  EXPECT_EQ(a.origin_m(), b.origin_m()) << what;
  for (int z = 0; z < a.dims().z; ++z)
    for (int y = 0; y < a.dims().y; ++y)
      ASSERT_TRUE(a.encoded_line(y, z) == b.encoded_line(y, z)) << what << ": line " << y << ", " << z;
}

TEST(SplitGrid, BoxesTileTheGridOnceEach) {
  for (const Dims d : {Dims{100, 60, 37}, Dims{9, 200, 64}, Dims{1, 1, 5}})
    for (int count : {1, 2, 3, 5, 8, 12}) {
      if (count > d.x * d.y * d.z) continue;
      std::vector<Box> boxes;
      try {
        boxes = split_grid(d, count);
      } catch (const InputError&) {
        continue;  // no factorisation fits (5 bricks of a 1 x 1 x 5 grid do)
      }
      ASSERT_EQ(boxes.size(), static_cast<std::size_t>(count));
      std::vector<int> covered(static_cast<std::size_t>(d.count()), 0);
      for (const Box& b : boxes) {
        ASSERT_FALSE(b.is_empty());
        for (int z = b.z0; z <= b.z1; ++z)
          for (int y = b.y0; y <= b.y1; ++y)
            for (int x = b.x0; x <= b.x1; ++x) ++covered[static_cast<std::size_t>(x + d.x * (y + d.y * z))];
      }
      EXPECT_TRUE(std::all_of(covered.begin(), covered.end(), [](int c) { return c == 1; }))
          << d.x << "x" << d.y << "x" << d.z << " in " << count;
    }
  EXPECT_THROW(split_grid({2, 2, 2}, 9), InputError);
  EXPECT_THROW(split_grid({2, 2, 2}, 0), InputError);
}

TEST(Bricks, AnyNumberOfBricksGivesTheOneProcessVolumeAndMesh) {
  TempDir dir;
  const auto scans = statue_scans(dir.path());
  const pipeline::ReconstructOptions opts = options();
  const pipeline::ReconstructResult whole = pipeline::reconstruct(scans.conf, opts);
  ASSERT_TRUE(whole.report.is_closed);
  ASSERT_TRUE(whole.alignment.has_value());
  for (int count : {1, 3, 8}) {
    const std::filesystem::path work = dir.path() / ("work" + std::to_string(count));
    std::filesystem::create_directories(work);
    const pipeline::ReconstructResult bricked =
        reconstruct_in_bricks(scans.conf, opts,
                              {.count = count, .threads_per_brick = 1, .work_dir = work, .run = in_process()})
            .result;
    const std::string what = std::to_string(count) + " bricks";
    EXPECT_EQ(bricked.mesh.positions, whole.mesh.positions) << what;
    EXPECT_EQ(bricked.mesh.triangles, whole.mesh.triangles) << what;
    EXPECT_EQ(bricked.report.genus, whole.report.genus) << what;
    EXPECT_EQ(bricked.merged.seen, whole.merged.seen) << what;
    expect_same_volume(*bricked.volume, *whole.volume, what);
    EXPECT_EQ(read_plan(work / "plan.json").bricks.size(), static_cast<std::size_t>(count));
  }
}

// The evaluation in bricks reads the scans again at the plan's poses: its
// figures are the one-process run's.
TEST(Bricks, TheEvaluationIsTheOneProcessOne) {
  TempDir dir;
  const auto scans = statue_scans(dir.path());
  pipeline::ReconstructOptions opts = options();
  opts.keep_volume = false;
  opts.evaluate = true;
  const pipeline::ReconstructResult whole = pipeline::reconstruct(scans.conf, opts);
  const pipeline::ReconstructResult bricked =
      reconstruct_in_bricks(scans.conf, opts,
                            {.count = 2, .threads_per_brick = 1, .work_dir = dir.path(), .run = in_process()})
          .result;
  ASSERT_TRUE(whole.scan_to_mesh && bricked.scan_to_mesh && whole.invented && bricked.invented);
  EXPECT_GT(whole.scan_to_mesh->points, 1000u);
  EXPECT_EQ(bricked.scan_to_mesh->points, whole.scan_to_mesh->points);
  EXPECT_EQ(bricked.scan_to_mesh->mean_m, whole.scan_to_mesh->mean_m);
  EXPECT_EQ(bricked.scan_to_mesh->p99_m, whole.scan_to_mesh->p99_m);
  EXPECT_EQ(bricked.invented->invented_m2, whole.invented->invented_m2);
  EXPECT_FALSE(whole.vertex_distance_m.empty());
  EXPECT_EQ(bricked.vertex_distance_m, whole.vertex_distance_m);
}

// The assembled bricks against the one-process merge, before any stage:
// the volume, its weak evidence and its scalars.
TEST(Bricks, AssembledBricksAreTheOneProcessMergeWithItsEvidence) {
  TempDir dir;
  const auto scans = statue_scans(dir.path());
  const pipeline::ReconstructOptions opts = options();
  std::vector<scan::AlignedScan> loaded = scan::load_scans(scans.conf);
  const pipeline::MergedScans whole =
      pipeline::align_and_merge(loaded, pipeline::align_options_for(opts), pipeline::merge_options_for(opts));
  const Campaign c = plan_campaign(scans.conf, opts, 4, 1);
  std::vector<std::filesystem::path> files;
  for (std::size_t b = 0; b < c.plan.bricks.size(); ++b) {
    files.push_back(dir.path() / ("b" + std::to_string(b) + ".hfv"));
    merge_brick(c.plan, b, files.back());
  }
  const volume::Volume assembled = assemble(c.plan, files);
  expect_same_volume(assembled, whole.volume, "volume");
  ASSERT_TRUE(assembled.evidence().weak && whole.volume.evidence().weak);
  expect_same_volume(*assembled.evidence().weak, *whole.volume.evidence().weak, "weak evidence");
  EXPECT_GT(volume::volume_stats(*assembled.evidence().weak).unseen, 0);
  EXPECT_EQ(assembled.evidence().scan_disagreement_m, whole.volume.evidence().scan_disagreement_m);
  EXPECT_EQ(assembled.evidence().scan_spacing_m, whole.volume.evidence().scan_spacing_m);
  // A brick's file in another's place is refused, naming the file.
  std::swap(files[0], files[1]);
  EXPECT_THROW(assemble(c.plan, files), InputError);
}

TEST(Bricks, ThePlanReadsBackExactly) {
  TempDir dir;
  const auto scans = statue_scans(dir.path());
  const Campaign c = plan_campaign(scans.conf, options(), 6, 2);
  write_plan(c.plan, dir.path() / "plan.json");
  const Plan back = read_plan(dir.path() / "plan.json");
  ASSERT_EQ(back.poses.size(), c.plan.poses.size());
  for (std::size_t i = 0; i < back.poses.size(); ++i) {
    EXPECT_EQ(back.poses[i].t, c.plan.poses[i].t);
    EXPECT_EQ(back.poses[i].q, c.plan.poses[i].q);
  }
  EXPECT_EQ(back.merge.grid, c.plan.merge.grid);
  EXPECT_EQ(back.merge.voxel_size_m, c.plan.merge.voxel_size_m);
  EXPECT_EQ(back.merge.ramp_voxels, c.plan.merge.ramp_voxels);
  EXPECT_EQ(back.merge.deep_back_voxels, c.plan.merge.deep_back_voxels);
  EXPECT_EQ(back.merge.threads, 2);
  EXPECT_EQ(back.scan_disagreement_m, c.plan.scan_disagreement_m);
  ASSERT_EQ(back.bricks.size(), 6u);
  for (std::size_t b = 0; b < 6; ++b) {
    EXPECT_EQ(back.bricks[b].box, c.plan.bricks[b].box);
    EXPECT_EQ(back.bricks[b].scans, c.plan.bricks[b].scans);
  }
}

TEST(Bricks, ABrickWhoseScanIsDamagedNamesTheBrickAndTheScan) {
  TempDir dir;
  const auto scans = statue_scans(dir.path());
  const Campaign c = plan_campaign(scans.conf, options(), 2, 1);
  // The third scan of the .conf, damaged after the plan was made (another
  // machine's copy, say).
  const std::vector<scan::ConfEntry> entries = scan::read_conf(scans.conf);
  std::filesystem::resize_file(entries[2].file, 100);
  const std::size_t brick =
      std::find(c.plan.bricks[0].scans.begin(), c.plan.bricks[0].scans.end(), 2u) != c.plan.bricks[0].scans.end() ? 0
                                                                                                                  : 1;
  try {
    merge_brick(c.plan, brick, dir.path() / "brick.hfv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("brick " + std::to_string(brick + 1) + " of 2"), std::string::npos) << m;
    EXPECT_NE(m.find("scans.conf:" + std::to_string(entries[2].line)), std::string::npos) << m;
    EXPECT_NE(m.find(entries[2].file.filename().string()), std::string::npos) << m;
  }
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "brick.hfv"));
}

TEST(Bricks, ABrickOverTheMemoryLimitIsRefusedUpFrontNamingIt) {
  TempDir dir;
  const auto scans = statue_scans(dir.path());
  pipeline::ReconstructOptions opts = options();
  opts.max_memory_bytes = 30'000'000;  // below any brick's program and scans
  try {
    plan_campaign(scans.conf, opts, 2, 1);
    FAIL() << "no error";
  } catch (const ResourceError& e) {
    EXPECT_NE(std::string(e.what()).find("brick 1 of 2"), std::string::npos) << e.what();
  }
}

TEST(Bricks, APlanThatIsNotOneIsRefusedNamingTheFieldOrTheByte) {
  TempDir dir;
  const std::filesystem::path path = dir.path() / "plan.json";
  auto refused = [&](const std::string& text, const std::string& expected) {
    std::ofstream(path) << text;
    try {
      read_plan(path);
      ADD_FAILURE() << "no error for " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  refused("{\"format\": ", "byte");
  refused("{\"merge\": {}}", "not a holefill brick plan");
  refused("{\"format\": \"holefill brick plan 1\", \"conf\": \"a.conf\", \"merge\": {\"voxel_size_m\": \"x\"}}",
          "field merge/voxel_size_m");
}

}  // namespace
}  // namespace holefill::bricks
