// The whole pipeline on known answers: implicit shapes of known genus
// (sphere 0, torus 1, double torus 2), meshed, scanned by the virtual
// scanner, written as Stanford scans and read back by reconstruct(). The
// reconstruction must be closed, manifold, of the shape's genus, one large
// component, and lie within half a voxel of the true surface wherever a scan
// saw it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <tuple>
#include <vector>

#include "pipeline/pipeline.h"
#include "synthetic_scans.h"

namespace holefill::pipeline {
namespace {

using testing::cap_error;
using testing::CapError;
using testing::ScanSetup;
using testing::Scene;

// Every shape is scaled to this largest extent and reconstructed at 1/60 of
// it; the scanner samples at half the voxel, the shape's mesh at a third.
constexpr float kSizeM = 0.1f;
constexpr float kVoxelM = kSizeM / 60;
constexpr int kViews = 24;
// Specks: components of isolated SEEN voxels or of unseen corners of the
// grid are far below this; the shapes' meshes are thousands of faces.
constexpr std::size_t kSpeckFaces = 100;

// Vertices where the scanner saw the surface (a scan point within a voxel)
// must all lie within half a voxel of it. The others were inferred by the
// filler: VRIP's rule also closes the UNSEEN space in the corners of the
// grid that no line of sight crossed (separate sheets, up to some 15 voxels
// off: its documented flaw), which is a few per cent of the vertices on the
// flat tori; the minimum cut labels that space outside, so with it almost
// every vertex is observed.
constexpr double kMaxObservedErrorVoxels = 0.5;
double tolerated_unobserved(Filler filler) { return filler == Filler::kVrip ? 0.08 : 0.01; }

ScanSetup setup_for(float voxel_m, int views = kViews) {
  return {.mesh_voxel_m = voxel_m / 3, .views = views, .spacing_m = voxel_m / 2};
}

ReconstructOptions options(Filler filler, std::string recipe, double voxel_m = kVoxelM) {
  ReconstructOptions opts;
  opts.voxel_size_m = voxel_m;
  opts.ramp_voxels = 3.0f;
  opts.carve = true;
  // Full carving: every line of sight that sees a surface carves in front of
  // it. The pipeline's default is VRIP's conservative carving (a margin of a
  // voxel round each scan's silhouette), which leaves UNSEEN fringes that
  // VRIP's rule would turn into surface (the torus then has genus 3).
  opts.carve_margin_voxels = 0.0f;
  opts.recipe = std::move(recipe);
  opts.filler = filler;
  opts.min_component_faces = kSpeckFaces;
  return opts;
}

struct Run {
  ReconstructResult result;
  testing::SurfaceError error;
};

Run scan_and_reconstruct(const Scene& scene, const ScanSetup& setup, const ReconstructOptions& opts) {
  const testing::TempDir dir;
  const testing::WrittenScans scans = testing::write_scene_scans(scene, setup, dir.path());
  Run run{.result = reconstruct(scans.conf, opts), .error = {}};
  run.error = testing::surface_error(run.result.mesh, scene, scans.points_m, opts.voxel_size_m);
  return run;
}

Scene scene_of(shapes::Kind kind, float size_m = kSizeM) {
  return {.shape = {.kind = kind, .center = {0.01f, -0.02f, 0.03f}, .scale = testing::scale_for_size(kind, size_m)}};
}

// Closed, manifold, of the given genus, and one large component: any other
// component has under a tenth of the faces (VRIP's corner sheets).
void expect_closed_one_large_component_of_genus(const ReconstructResult& r, int genus) {
  EXPECT_TRUE(r.report.is_manifold) << r.report.nonmanifold_edges << " non-manifold edges, "
                                    << r.report.nonmanifold_vertices << " non-manifold vertices";
  EXPECT_TRUE(r.report.is_closed) << r.report.boundary_loops << " boundary loops";
  ASSERT_TRUE(r.report.genus.has_value());
  EXPECT_EQ(*r.report.genus, genus);
  EXPECT_EQ(r.report.largest_component_genus.value_or(-1), genus);
  const std::vector<std::size_t> faces = testing::component_face_counts(r.mesh);
  ASSERT_FALSE(faces.empty());
  EXPECT_EQ(std::count_if(faces.begin(), faces.end(), [&](std::size_t n) { return n * 10 >= r.report.faces; }), 1)
      << faces.size() << " components, the largest " << faces[0] << " of " << r.report.faces << " faces";
}

void expect_on_the_surface(const testing::SurfaceError& e, Filler filler) {
  EXPECT_LE(e.max_voxels, kMaxObservedErrorVoxels) << "rms " << e.rms_voxels;
  EXPECT_LE(e.unobserved_fraction, tolerated_unobserved(filler))
      << "unobserved vertices up to " << e.unobserved_max_voxels << " voxels off";
}

// ---------------------------------------------------------------------------
// Shapes x fillers x recipes

using ShapeCase = std::tuple<shapes::Kind, Filler, std::string>;

class PipelineShapes : public ::testing::TestWithParam<ShapeCase> {};

TEST_P(PipelineShapes, ClosedManifoldOfTheShapesGenusOnTheSurface) {
  const auto& [kind, filler, recipe] = GetParam();
  const Scene scene = scene_of(kind);
  const auto [r, e] = scan_and_reconstruct(scene, setup_for(kVoxelM), options(filler, recipe));
  expect_closed_one_large_component_of_genus(r, scene.shape.genus());
  expect_on_the_surface(e, filler);
  RecordProperty("genus", std::to_string(r.report.genus.value_or(-1)));
  RecordProperty("rms_voxels", std::to_string(e.rms_voxels));
  RecordProperty("max_voxels", std::to_string(e.max_voxels));
  RecordProperty("unobserved", std::to_string(e.unobserved_fraction));
  std::printf(
      "  %s %s %s: genus %lld, %zu faces, %zu comps, observed error rms %.3f max %.3f voxels; "
      "unobserved %.2f %% (max %.2f voxels); %.2f s\n",
      std::string(shapes::name(kind)).c_str(), std::string(name(filler)).c_str(), recipe.c_str(),
      static_cast<long long>(r.report.genus.value_or(-1)), r.report.faces, r.report.components, e.rms_voxels,
      e.max_voxels, 100 * e.unobserved_fraction, e.unobserved_max_voxels, r.timings.total_s);
}

std::string case_name(const ::testing::TestParamInfo<ShapeCase>& info) {
  const auto& [kind, filler, recipe] = info.param;
  std::string s = std::string(shapes::name(kind)) + "_" + std::string(name(filler)) + "_" +
                  (recipe == "none" ? "no_ops" : "default_ops");
  for (char& c : s)
    if (c == '-') c = '_';
  return s;
}

INSTANTIATE_TEST_SUITE_P(KnownGenus, PipelineShapes,
                         ::testing::Combine(::testing::Values(shapes::Kind::kSphere, shapes::Kind::kTorus,
                                                              shapes::Kind::kDoubleTorus),
                                            ::testing::Values(Filler::kVrip, Filler::kCut),
                                            ::testing::Values(std::string("none"), std::string(kDefaultRecipe))),
                         case_name);

// ---------------------------------------------------------------------------
// Invariance

TEST(PipelineInvariance, RigidMotionKeepsGenusAndAccuracy) {
  Scene scene = scene_of(shapes::Kind::kDoubleTorus);
  scene.motion.q = testing::axis_angle({1, 2, 3}, 0.7f);
  scene.motion.t = {0.3f, -0.2f, 0.5f};
  const auto [r, e] =
      scan_and_reconstruct(scene, setup_for(kVoxelM), options(Filler::kCut, std::string(kDefaultRecipe)));
  expect_closed_one_large_component_of_genus(r, 2);
  expect_on_the_surface(e, Filler::kCut);
  std::printf("  moved double torus: genus %lld, error rms %.3f max %.3f voxels\n",
              static_cast<long long>(r.report.genus.value_or(-1)), e.rms_voxels, e.max_voxels);
}

TEST(PipelineInvariance, ScalingShapeAndVoxelKeepsGenusAndRelativeError) {
  const Scene small = scene_of(shapes::Kind::kTorus, kSizeM);
  const Scene large = scene_of(shapes::Kind::kTorus, 2 * kSizeM);
  const auto opts_small = options(Filler::kCut, std::string(kDefaultRecipe), kVoxelM);
  const auto opts_large = options(Filler::kCut, std::string(kDefaultRecipe), 2 * kVoxelM);
  const auto [a, ea] = scan_and_reconstruct(small, setup_for(kVoxelM), opts_small);
  const auto [b, eb] = scan_and_reconstruct(large, setup_for(2 * kVoxelM), opts_large);
  expect_closed_one_large_component_of_genus(a, 1);
  expect_closed_one_large_component_of_genus(b, 1);
  // The same problem in other units: the errors in voxels agree to round-off
  // of the grid placement, far below the half-voxel bound.
  EXPECT_NEAR(ea.rms_voxels, eb.rms_voxels, 0.02);
  EXPECT_NEAR(ea.max_voxels, eb.max_voxels, 0.1);
  EXPECT_NEAR(static_cast<double>(a.report.faces), static_cast<double>(b.report.faces), 0.01 * a.report.faces);
  std::printf("  torus x1 / x2: rms %.4f / %.4f, max %.3f / %.3f voxels, faces %zu / %zu\n", ea.rms_voxels,
              eb.rms_voxels, ea.max_voxels, eb.max_voxels, a.report.faces, b.report.faces);
}

// ---------------------------------------------------------------------------
// A pocket the scanner cannot see into, from few views: both volume fillers
// still give a closed manifold.

class PipelinePocket : public ::testing::TestWithParam<Filler> {};

TEST_P(PipelinePocket, PocketSphereFromFewViewsIsClosed) {
  const Scene scene = scene_of(shapes::Kind::kPocketSphere);
  const ReconstructResult r =
      scan_and_reconstruct(scene, setup_for(kVoxelM, 4), options(GetParam(), std::string(kDefaultRecipe))).result;
  EXPECT_TRUE(r.report.is_manifold);
  EXPECT_TRUE(r.report.is_closed) << r.report.boundary_loops << " boundary loops";
  EXPECT_GT(r.report.faces, 1000u);
  std::printf("  pocket sphere %s: genus %lld, %zu components; %.2f s\n", std::string(name(GetParam())).c_str(),
              static_cast<long long>(r.report.genus.value_or(-1)), r.report.components, r.timings.total_s);
}

// The cut caps the pocket's mouth instead of leaving VRIP's sheets across
// the unseen chamber walls: the sphere's genus 0 is recovered.
TEST(PipelinePocketCut, PocketSphereFromFewViewsHasGenusZero) {
  const Scene scene = scene_of(shapes::Kind::kPocketSphere);
  const ReconstructResult r = scan_and_reconstruct(scene, setup_for(kVoxelM, 4), options(Filler::kCut, "none")).result;
  expect_closed_one_large_component_of_genus(r, 0);
}

INSTANTIATE_TEST_SUITE_P(Fillers, PipelinePocket, ::testing::Values(Filler::kVrip, Filler::kCut),
                         [](const ::testing::TestParamInfo<Filler>& info) { return std::string(name(info.param)); });

}  // namespace
}  // namespace holefill::pipeline

namespace holefill::pipeline {
namespace {

// ---------------------------------------------------------------------------
// Handle removal respects the evidence: a real thin handle that the scanner
// saw all round survives, even when the user asks for genus 0.

TEST(PipelineHandles, ThinTorusSeenAllRoundKeepsItsHandle) {
  // A tube 4 mm across on a ring of 11.4 mm, at the dragon's 0.35 mm voxel,
  // with every default of reconstruct (ramp, carving, recipe, cut, handles).
  const float scale = 0.002f / 0.35f;
  const Scene scene{.shape = {.kind = shapes::Kind::kTorus, .center = {0.001f, -0.002f, 0.0f}, .scale = scale}};
  ReconstructOptions opts;
  opts.voxel_size_m = 0.00035;
  for (const std::optional<std::int64_t> target : {std::optional<std::int64_t>{}, std::optional<std::int64_t>{0}}) {
    opts.handles.genus_target = target;
    const auto run = scan_and_reconstruct(scene, setup_for(0.00035f), opts);
    const ReconstructResult& r = run.result;
    EXPECT_TRUE(r.report.is_closed);
    EXPECT_EQ(r.report.components, 1u);
    EXPECT_EQ(r.report.genus.value_or(-1), 1) << (target ? "with --genus-target 0" : "default");
    ASSERT_TRUE(r.handles.has_value());
    EXPECT_EQ(r.handles->removed_by_fill + r.handles->removed_by_cut, 0);
  }
}

}  // namespace
}  // namespace holefill::pipeline

namespace holefill::pipeline {
namespace {

// ---------------------------------------------------------------------------
// Alignment: scans whose written poses are off by about a voxel merge into
// two surfaces a voxel apart, and the cut alone (no handle stage, which
// would hide it) leaves a mesh in many pieces; reconstruct --align brings
// back the shape's genus in one piece and the half-voxel accuracy.

TEST(PipelineAlign, MisalignedScansGetTheirTopologyAndAccuracyBack) {
  // 60 mm across at a 1 mm voxel; poses off by about 1 mm and 1 degree.
  const float voxel = 0.001f;
  const Scene scene = scene_of(shapes::Kind::kDoubleTorus, 60 * voxel);
  ScanSetup setup = setup_for(voxel);
  setup.misalign_translation_m = 1.0f * voxel;
  setup.misalign_rotation_rad = 1.0f * 3.14159265f / 180;
  ReconstructOptions opts;
  opts.voxel_size_m = voxel;
  opts.remove_handles = false;
  opts.align = false;
  const auto given = scan_and_reconstruct(scene, setup, opts);
  opts.align = true;
  const auto aligned = scan_and_reconstruct(scene, setup, opts);
  std::printf(
      "  misaligned double torus: genus %lld in %zu pieces, error max %.2f voxels; aligned: genus %lld in "
      "%zu pieces, error max %.2f voxels\n",
      static_cast<long long>(given.result.report.genus.value_or(-1)), given.result.report.components,
      given.error.max_voxels, static_cast<long long>(aligned.result.report.genus.value_or(-1)),
      aligned.result.report.components, aligned.error.max_voxels);
  EXPECT_GT(given.result.report.components, 1u);
  EXPECT_GT(given.error.max_voxels, 1.0);
  EXPECT_TRUE(aligned.result.report.is_closed);
  EXPECT_TRUE(aligned.result.report.is_manifold);
  EXPECT_EQ(aligned.result.report.components, 1u);
  EXPECT_EQ(aligned.result.report.genus.value_or(-1), 2);
  EXPECT_LE(aligned.error.max_voxels, kMaxObservedErrorVoxels);
  ASSERT_TRUE(aligned.result.alignment.has_value());
  EXPECT_LT(aligned.result.alignment->after.median_m, 0.2 * aligned.result.alignment->before.median_m);
}

// The evidence travels with a saved volume: `merge` then reconstruct of the
// file gives the mesh and the handle stage's figures that reconstruct gives
// from the scans, and the handles reported on the kept volume are the ones
// the run said it kept, with the same verdicts.
TEST(PipelineEvidence, SavedVolumesGiveWhatTheInMemoryRunGave) {
  const float voxel = 0.001f;
  const Scene scene = scene_of(shapes::Kind::kDoubleTorus, 60 * voxel);
  ScanSetup setup = setup_for(voxel);
  setup.misalign_translation_m = 0.5f * voxel;  // something for the alignment and the weak evidence
  setup.misalign_rotation_rad = 0.5f * 3.14159265f / 180;
  const testing::TempDir dir;
  const testing::WrittenScans scans = testing::write_scene_scans(scene, setup, dir.path());
  ReconstructOptions opts;
  opts.voxel_size_m = voxel;
  opts.handles.max_loop_m = 0.004;  // so that handles are kept, some located
  opts.keep_volume = true;
  opts.handles.explain_kept = true;
  const ReconstructResult direct = reconstruct(scans.conf, opts);
  ASSERT_TRUE(direct.handles && direct.volume);

  // As `holefill merge` writes it.
  std::vector<scan::AlignedScan> loaded = scan::load_scans(scans.conf);
  MergedScans merged = align_and_merge(loaded, align_options_for(opts), merge_options_for(opts));
  ASSERT_TRUE(merged.volume.evidence().weak.has_value());
  EXPECT_GT(merged.volume.evidence().scan_disagreement_m, 0);
  EXPECT_GT(merged.volume.evidence().scan_spacing_m, 0);
  volume::write_volume(merged.volume, dir.path() / "merged.hfv");
  opts.keep_volume = false;
  const ReconstructResult from_file = reconstruct_volume(volume::read_volume(dir.path() / "merged.hfv"), opts);
  EXPECT_EQ(from_file.mesh.positions, direct.mesh.positions);
  EXPECT_EQ(from_file.mesh.triangles, direct.mesh.triangles);
  ASSERT_TRUE(from_file.handles.has_value());
  EXPECT_EQ(from_file.handles->after.genus, direct.handles->after.genus);
  EXPECT_EQ(from_file.handles->applied.size(), direct.handles->applied.size());
  EXPECT_EQ(from_file.handles->flipped_voxels, direct.handles->flipped_voxels);
  const volume::Volume read = volume::read_volume(dir.path() / "merged.hfv");
  ASSERT_TRUE(read.evidence().weak.has_value());
  EXPECT_EQ(volume::volume_stats(*read.evidence().weak).unseen,
            volume::volume_stats(*merged.volume.evidence().weak).unseen);
  EXPECT_EQ(read.evidence().scan_spacing_m, merged.volume.evidence().scan_spacing_m);

  // The kept volume: filled, with its own evidence; its handles are the kept ones.
  volume::write_volume(*direct.volume, dir.path() / "kept.hfv");
  const volume::Volume kept = volume::read_volume(dir.path() / "kept.hfv");
  ASSERT_TRUE(kept.evidence().unseen_before_fill.has_value());
  const volume::Volume* weak = kept.evidence().weak ? &*kept.evidence().weak : nullptr;
  const handles::HandleReport report = handles::find_handles(kept, &*kept.evidence().unseen_before_fill,
                                                             {.radius_voxels = direct.handles->search_radius_voxels,
                                                              .removal_rule = handles::evidence_rule_for(kept),
                                                              .weak_evidence = weak});
  EXPECT_EQ(static_cast<std::int64_t>(direct.handles->kept.size()) + direct.handles->kept_unlocated,
            direct.handles->after.genus);
  EXPECT_EQ(report.before.genus, direct.handles->after.genus);
  EXPECT_EQ(report.unlocated, direct.handles->kept_unlocated);
  ASSERT_EQ(report.handles.size(), direct.handles->kept.size());
  for (std::size_t k = 0; k < report.handles.size(); ++k) {
    const handles::RepairSite& a = report.handles[k].cheaper();
    const handles::RepairSite& b = direct.handles->kept[k].handle.cheaper();
    EXPECT_EQ(a.repair, b.repair) << k;
    EXPECT_EQ(a.voxels, b.voxels) << k;
    EXPECT_EQ(a.allowed, b.allowed) << k;
    EXPECT_NEAR(a.position_m.x, b.position_m.x, voxel) << k;
  }
}

}  // namespace
}  // namespace holefill::pipeline

namespace holefill::pipeline {
namespace {

// ---------------------------------------------------------------------------
// Caps that continue the surface: a sphere of radius 35 mm whose top (a cone
// about +y) returns no data, and a torus seen only from above, reconstructed
// at 1 mm with every default. The cut's lids are flat; the default caps are
// faired against the surface around each hole and must lie on the true one,
// while every vertex the scans saw stays exactly where it was.

struct CapRun {
  ReconstructResult flat, smooth;
  CapError flat_error, smooth_error;
};

CapRun reconstruct_both_ways(const Scene& scene, Vec3f no_data_direction, float half_angle_deg) {
  ScanSetup setup{.mesh_voxel_m = 0.0007f, .views = 16, .spacing_m = 0.0005f};
  setup.no_data_caps = {{.direction = no_data_direction, .half_angle_deg = half_angle_deg}};
  const testing::TempDir dir;
  const testing::WrittenScans scans = testing::write_scene_scans(scene, setup, dir.path());
  ReconstructOptions opts;
  opts.voxel_size_m = 0.001;
  CapRun run;
  run.smooth = reconstruct(scans.conf, opts);
  opts.smooth_caps = false;
  run.flat = reconstruct(scans.conf, opts);
  run.flat_error = cap_error(run.flat.mesh, scene.shape, no_data_direction, half_angle_deg);
  run.smooth_error = cap_error(run.smooth.mesh, scene.shape, no_data_direction, half_angle_deg);
  return run;
}

// Both are closed, of the shape's genus, in one piece; the smooth one has
// the flat one's faces, and its vertices away from the cap are the flat
// one's to the bit.
void expect_same_mesh_off_the_cap(const CapRun& run, const shapes::Shape& shape, Vec3f direction,
                                  float half_angle_deg) {
  for (const ReconstructResult* r : {&run.flat, &run.smooth}) {
    EXPECT_TRUE(r->report.is_closed);
    EXPECT_EQ(r->report.genus.value_or(-1), shape.genus());
    EXPECT_EQ(r->report.components, 1u);
  }
  ASSERT_EQ(run.smooth.mesh.triangles, run.flat.mesh.triangles);
  const float cos_off = std::cos((half_angle_deg + 10) * 3.14159265f / 180);
  std::size_t off_cap = 0;
  for (std::size_t v = 0; v < run.flat.mesh.positions.size(); ++v) {
    const Vec3f p = run.flat.mesh.positions[v];
    if (dot(normalized(p - shape.center), normalized(direction)) > cos_off) continue;
    ++off_cap;
    EXPECT_EQ(run.smooth.mesh.positions[v], p) << "vertex " << v;
  }
  EXPECT_GT(off_cap, run.flat.mesh.positions.size() / 2);
}

class PipelineCappedSphere : public ::testing::TestWithParam<float> {};

TEST_P(PipelineCappedSphere, GetsARoundCapNotAFlatLid) {
  const float half_angle = GetParam();
  const Scene scene{.shape = {.kind = shapes::Kind::kSphere, .center = {0.001f, -0.002f, 0.0f}, .scale = 0.035f}};
  const CapRun run = reconstruct_both_ways(scene, {0, 1, 0}, half_angle);
  std::printf(
      "  sphere of 35 mm, no data within %.0f deg of +y, at 1 mm: cap error mean / max: flat %.2f / %.2f mm, "
      "smooth %.2f / %.2f mm (%zu vertices); caps %.3f s of %.3f s\n",
      half_angle, run.flat_error.mean_m * 1e3, run.flat_error.max_m * 1e3, run.smooth_error.mean_m * 1e3,
      run.smooth_error.max_m * 1e3, run.smooth_error.vertices, run.smooth.timings.caps_s, run.smooth.timings.total_s);
  expect_same_mesh_off_the_cap(run, scene.shape, {0, 1, 0}, half_angle);
  ASSERT_TRUE(run.smooth.caps.has_value());
  EXPECT_EQ(run.smooth.caps->kept_caps, 0u);
  // The sphere curves toward closing: its cap is curved, not the rim's plane.
  ASSERT_FALSE(run.smooth.caps->list.empty());
  EXPECT_EQ(run.smooth.caps->list.front().shape, fill::CapShape::kCurved) << run.smooth.caps->list.front().reason;
  if (half_angle == 40.0f) {
    // The flat lid is some 8 mm below the top (7 to 8, by where the grid
    // falls); the goal of docs/pipeline.md: mean below half a voxel,
    // maximum below 1.5 voxels.
    EXPECT_GT(run.flat_error.max_m, 0.007);
    EXPECT_LT(run.smooth_error.mean_m, 0.0005);
    EXPECT_LT(run.smooth_error.max_m, 0.0015);
  } else {
    EXPECT_LT(run.smooth_error.mean_m, 0.25 * run.flat_error.mean_m);
    EXPECT_LT(run.smooth_error.max_m, 0.25 * run.flat_error.max_m);
  }
}

INSTANTIATE_TEST_SUITE_P(HalfAngles, PipelineCappedSphere, ::testing::Values(20.0f, 40.0f, 60.0f),
                         [](const ::testing::TestParamInfo<float>& info) {
                           return "cap_" + std::to_string(static_cast<int>(info.param)) + "_deg";
                         });

TEST(PipelineCaps, TorusSeenFromAboveGetsARoundUnderside) {
  // A ring of 30 mm, tube 10.5 mm, axis z; no data within 80 degrees of -z:
  // the underside of the tube, from below its outer equator to its inner one.
  const Scene scene{.shape = {.kind = shapes::Kind::kTorus, .center = {0.001f, -0.002f, 0.0f}, .scale = 0.03f}};
  const CapRun run = reconstruct_both_ways(scene, {0, 0, -1}, 80);
  std::printf(
      "  torus seen from above at 1 mm: underside error mean / max: flat %.2f / %.2f mm, smooth %.2f / %.2f mm\n",
      run.flat_error.mean_m * 1e3, run.flat_error.max_m * 1e3, run.smooth_error.mean_m * 1e3,
      run.smooth_error.max_m * 1e3);
  expect_same_mesh_off_the_cap(run, scene.shape, {0, 0, -1}, 80);
  // The underside's rim is planar and steep, but the tube curves toward it.
  ASSERT_TRUE(run.smooth.caps.has_value());
  ASSERT_FALSE(run.smooth.caps->list.empty());
  EXPECT_EQ(run.smooth.caps->list.front().shape, fill::CapShape::kCurved) << run.smooth.caps->list.front().reason;
  // The tube's underside is no height field (vertical at both equators),
  // so it is faired on the mesh: round, not a plate, though its worst
  // vertex (at the steep inner rim) gains little.
  EXPECT_LT(run.smooth_error.mean_m, 0.5 * run.flat_error.mean_m);
  EXPECT_LT(run.smooth_error.max_m, run.flat_error.max_m);
}

}  // namespace
}  // namespace holefill::pipeline
