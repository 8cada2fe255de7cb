// The kept volume holds the shaped caps (fill::write_caps_to_volume through
// reconstruct's keep_volume): extracting it again gives a closed mesh of the
// shape's genus whose caps are round like the pipeline's mesh, while every
// observed voxel and every carved one is as the cut left it.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <vector>

#include "extract/extract.h"
#include "pipeline/pipeline.h"
#include "synthetic_scans.h"

namespace holefill::pipeline {
namespace {

using testing::cap_error;
using testing::CapError;
using testing::Scene;

// The same scans reconstructed three ways, each keeping its volume: the
// default (smooth caps), flat caps (the volume as the cut and the handle
// stage leave it), and no fill (the volume before the cut).
struct KeptVolumes {
  ReconstructResult smooth, flat, unfilled;
};

KeptVolumes reconstruct_keeping_volumes(const Scene& scene, Vec3f no_data_direction, float half_angle_deg) {
  testing::ScanSetup setup{.mesh_voxel_m = 0.0007f, .views = 16, .spacing_m = 0.0005f};
  setup.no_data_caps = {{.direction = no_data_direction, .half_angle_deg = half_angle_deg}};
  const testing::TempDir dir;
  const testing::WrittenScans scans = testing::write_scene_scans(scene, setup, dir.path());
  ReconstructOptions opts;
  opts.voxel_size_m = 0.001;
  opts.keep_volume = true;
  KeptVolumes kept;
  kept.smooth = reconstruct(scans.conf, opts);
  opts.smooth_caps = false;
  kept.flat = reconstruct(scans.conf, opts);
  opts.filler = Filler::kNone;
  kept.unfilled = reconstruct(scans.conf, opts);
  return kept;
}

bool is_inside(const volume::Element& e) { return extract::sample_value(e, extract::Fill::kVrip) < 0; }

// Observed SEEN voxels (weight > 0) are bit for bit those of the volume
// without caps; voxels carved before the cut are too, and stay outside. The
// kept volume's grid may have grown where a cap left it (CapsVolumeStats::
// grown): its voxels are compared by world position, and the grown part
// holds no evidence. Returns how many voxels of the old grid differ at all.
std::int64_t expect_evidence_kept(const KeptVolumes& kept) {
  const volume::Volume& with_caps = *kept.smooth.volume;
  const volume::Volume& without = *kept.flat.volume;
  const volume::Volume& before = *kept.unfilled.volume;
  const std::array<int, 6> grown = kept.smooth.caps_volume->grown;
  const Dims d = without.dims();
  EXPECT_EQ(before.dims(), d);
  EXPECT_EQ(with_caps.dims(), (Dims{d.x + grown[0] + grown[1], d.y + grown[2] + grown[3], d.z + grown[4] + grown[5]}));
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(with_caps.origin_m()[a] + grown[2 * a] * with_caps.voxel_size_m(), without.origin_m()[a], 1e-12);
  std::vector<volume::Element> a(static_cast<std::size_t>(with_caps.dims().x)), b(static_cast<std::size_t>(d.x)),
      c(b.size());
  std::int64_t differ = 0, observed = 0, carved = 0, bad_observed = 0, bad_carved = 0;
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      with_caps.read_line(y + grown[2], z + grown[4], a);
      without.read_line(y, z, b);
      before.read_line(y, z, c);
      for (std::size_t x = 0; x < b.size(); ++x) {
        const volume::Element& now = a[x + static_cast<std::size_t>(grown[0])];
        differ += now != b[x];
        if (b[x].state == volume::State::kSeen && b[x].weight_q > 0) {
          ++observed;
          bad_observed += now != b[x];
        }
        if (c[x].state == volume::State::kEmpty) {
          ++carved;
          bad_carved += now != b[x] || is_inside(now);
        }
      }
    }
  EXPECT_GT(observed, 10000);
  EXPECT_GT(carved, 10000);
  EXPECT_EQ(bad_observed, 0) << "observed SEEN voxels changed";
  EXPECT_EQ(bad_carved, 0) << "carved voxels changed or made inside";
  return differ;
}

TEST(PipelineCapsVolume, KeptVolumeOfTheCappedSphereHoldsTheRoundCap) {
  const Scene scene{.shape = {.kind = shapes::Kind::kSphere, .center = {0.001f, -0.002f, 0.0f}, .scale = 0.035f}};
  const Vec3f up{0, 1, 0};
  const KeptVolumes kept = reconstruct_keeping_volumes(scene, up, 40);
  ASSERT_TRUE(kept.smooth.volume && kept.flat.volume && kept.unfilled.volume);
  ASSERT_TRUE(kept.smooth.caps_volume.has_value());
  EXPECT_FALSE(kept.flat.caps_volume.has_value());

  const Mesh again = extract::extract_mesh(*kept.smooth.volume, {.fill = extract::Fill::kVrip});
  const mesh::TopologyReport report = mesh::topology_report(again);
  EXPECT_TRUE(report.is_closed);
  EXPECT_TRUE(report.is_manifold);
  EXPECT_EQ(report.genus.value_or(-1), 0);
  EXPECT_EQ(report.components, 1u);

  const CapError pipeline_cap = cap_error(kept.smooth.mesh, scene.shape, up, 40);
  const CapError volume_cap = cap_error(again, scene.shape, up, 40);
  const CapError flat_cap = cap_error(extract::extract_mesh(*kept.flat.volume), scene.shape, up, 40);
  const fill::CapsVolumeStats& s = *kept.smooth.caps_volume;
  std::printf(
      "  sphere of 35 mm, no data within 40 deg of +y, at 1 mm: cap error mean / max: flat volume %.2f / %.2f mm, "
      "pipeline mesh %.2f / %.2f mm, kept volume re-extracted %.2f / %.2f mm (%zu vertices); %zu caps, %lld "
      "derived voxels, %lld made inside, %lld made outside, %lld inconsistent\n",
      flat_cap.mean_m * 1e3, flat_cap.max_m * 1e3, pipeline_cap.mean_m * 1e3, pipeline_cap.max_m * 1e3,
      volume_cap.mean_m * 1e3, volume_cap.max_m * 1e3, volume_cap.vertices, s.caps,
      static_cast<long long>(s.derived_voxels), static_cast<long long>(s.made_inside),
      static_cast<long long>(s.made_outside), static_cast<long long>(s.inconsistent_voxels));
  // The lid sits some 8 mm below the top, so the voxels up to the round cap
  // turn inside; the goal of docs/pipeline.md holds for the volume too.
  EXPECT_GT(flat_cap.max_m, 0.007);
  EXPECT_GT(s.made_inside, 1000);
  EXPECT_LT(volume_cap.mean_m, 0.0005);
  EXPECT_LT(volume_cap.max_m, 0.0015);
  EXPECT_LT(volume_cap.mean_m, pipeline_cap.mean_m + 0.0002);
  EXPECT_EQ(s.inconsistent_voxels, 0);

  EXPECT_GT(expect_evidence_kept(kept), 1000);
}

TEST(PipelineCapsVolume, KeptVolumeOfTheTorusSeenFromAboveStaysATorus) {
  const Scene scene{.shape = {.kind = shapes::Kind::kTorus, .center = {0.001f, -0.002f, 0.0f}, .scale = 0.03f}};
  const Vec3f down{0, 0, -1};
  const KeptVolumes kept = reconstruct_keeping_volumes(scene, down, 80);
  ASSERT_TRUE(kept.smooth.volume && kept.flat.volume && kept.unfilled.volume);
  const Mesh again = extract::extract_mesh(*kept.smooth.volume, {.fill = extract::Fill::kVrip});
  const mesh::TopologyReport report = mesh::topology_report(again);
  EXPECT_TRUE(report.is_closed);
  EXPECT_EQ(report.genus.value_or(-1), 1);
  EXPECT_EQ(report.components, 1u);
  const CapError pipeline_cap = cap_error(kept.smooth.mesh, scene.shape, down, 80);
  const CapError volume_cap = cap_error(again, scene.shape, down, 80);
  const CapError flat_cap = cap_error(extract::extract_mesh(*kept.flat.volume), scene.shape, down, 80);
  std::printf(
      "  torus seen from above at 1 mm: underside error mean / max: flat volume %.2f / %.2f mm, pipeline mesh "
      "%.2f / %.2f mm, kept volume re-extracted %.2f / %.2f mm\n",
      flat_cap.mean_m * 1e3, flat_cap.max_m * 1e3, pipeline_cap.mean_m * 1e3, pipeline_cap.max_m * 1e3,
      volume_cap.mean_m * 1e3, volume_cap.max_m * 1e3);
  EXPECT_LT(volume_cap.mean_m, 0.5 * flat_cap.mean_m);
  EXPECT_GT(expect_evidence_kept(kept), 100);
}

// The bunny's kept volume, extracted again, is one closed piece of genus 0
// like the pipeline's mesh. Its caps pass within a voxel of observed voxels
// and of each other; before the write-back refused new pieces, the band's
// signs left two specks (8 and 20 faces) there.
ReconstructResult kept_bunny(double voxel_size_m, bool align = true) {
  ReconstructOptions opts;
  opts.voxel_size_m = voxel_size_m;
  opts.align = align;
  opts.keep_volume = true;
  return reconstruct(HOLEFILL_DATA_DIR "/bunny/scans/bun.conf", opts);
}

TEST(PipelineCapsVolume, KeptVolumeOfTheBunnyIsOnePieceOfGenusZero) {
  const ReconstructResult r = kept_bunny(0.0005);
  ASSERT_TRUE(r.volume && r.caps_volume);
  EXPECT_GT(r.caps_volume->caps, 10u);
  const mesh::TopologyReport report =
      mesh::topology_report(extract::extract_mesh(*r.volume, {.fill = extract::Fill::kVrip}));
  EXPECT_TRUE(report.is_closed);
  EXPECT_EQ(report.genus.value_or(-1), 0);
  EXPECT_EQ(report.components, 1u);
  EXPECT_EQ(r.report.components, 1u);
}

// At 0.25 mm, with the poses as given, one of the bunny's faired caps
// passes within a voxel of the observed surface and, written back, would
// join the two by a voxel: the kept volume extracted at genus 1 beside a
// mesh of genus 0. The write-back keeps that cap as the cut made it, so the
// two agree. (With the aligned poses no cap comes that close.)
TEST(PipelineCapsVolume, AFineBunnysKeptVolumeHasNoHandleTheMeshHasNot) {
  const ReconstructResult r = kept_bunny(0.00025, false);
  ASSERT_TRUE(r.volume && r.caps_volume);
  EXPECT_GE(r.caps_volume->caps_kept_flat, 1u);
  EXPECT_LT(r.caps_volume->caps_kept_flat, r.caps_volume->caps / 10);
  const mesh::TopologyReport report =
      mesh::topology_report(extract::extract_mesh(*r.volume, {.fill = extract::Fill::kVrip}));
  EXPECT_TRUE(report.is_closed);
  EXPECT_EQ(report.genus.value_or(-1), r.report.genus.value_or(-2));
  EXPECT_EQ(report.components, 1u);
}

}  // namespace
}  // namespace holefill::pipeline
