// VRIP's own volume of the bunny (../shared/data/vrip/bunny_0.5mm_carved.vri,
// vripnew -carve_conservative at 0.5 mm over the ten bundled scans, courtesy
// of the Stanford Computer Graphics Laboratory): read, compared voxel by
// voxel with holefill's merge of the same scans on the same grid, and
// reconstructed with the default fill. Skipped where the file is absent.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "merge/merge.h"
#include "pipeline/pipeline.h"
#include "scan/scan.h"
#include "volume/volume.h"

namespace holefill::pipeline {
namespace {

const std::filesystem::path kVri = HOLEFILL_SHARED_DATA_DIR "/vrip/bunny_0.5mm_carved.vri";
const std::filesystem::path kBunnyConf = HOLEFILL_DATA_DIR "/bunny/scans/bun.conf";
// Agreement of holefill's states with VRIP's, per VRIP state: lower bounds a
// little under what was measured (docs/formats.md): EMPTY 0.9651, UNSEEN
// 0.9988, SEEN 0.5801 (VRIP's SEEN band reaches 9 voxels in front of the
// surface, holefill's default 4), overall 0.9428.
constexpr double kMinAgreementEmpty = 0.96;
constexpr double kMinAgreementUnseen = 0.995;
constexpr double kMinAgreementSeen = 0.57;
constexpr double kMinAgreementOverall = 0.94;

class VriBunny : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (std::filesystem::exists(kVri)) vri_ = std::make_unique<volume::Volume>(volume::read_volume(kVri));
  }
  static void TearDownTestSuite() { vri_.reset(); }
  void SetUp() override {
    if (!vri_) GTEST_SKIP() << "shared data not present: " << kVri;
  }
  static std::unique_ptr<volume::Volume> vri_;
};
std::unique_ptr<volume::Volume> VriBunny::vri_;

TEST_F(VriBunny, HeaderAndStateCountsAreVripsVolume) {
  const volume::Volume& v = *vri_;
  EXPECT_EQ(v.dims(), (Dims{361, 340, 267}));
  EXPECT_EQ(v.voxel_size_m(), static_cast<double>(0.0005f));
  const volume::VolumeStats s = volume::volume_stats(v);
  // The README's counts (value 65535 / 0 with weight 0, weight > 0), plus
  // the 35 weight-0 voxels of other values VRIP's carving left: 14 below
  // 32768 (EMPTY), 21 above (UNSEEN).
  EXPECT_EQ(s.seen, 2710402);
  EXPECT_EQ(s.empty, 20788869 + 14);
  EXPECT_EQ(s.unseen, 9272274 + 21);
}

// holefill's merge of the same ten scans on VRIP's grid (same voxel, same
// voxel centres), with the reconstruct defaults (ramp 2 mm, conservative
// carving of 1 voxel, which reproduces VRIP's -carve_conservative).
TEST_F(VriBunny, StatesAgreeWithHolefillsMergeOfTheSameScans) {
  const volume::Volume& v = *vri_;
  const Dims d = v.dims();
  const double h = v.voxel_size_m();
  const auto o = v.origin_m();
  std::array<Vec3f, 2> bounds{};
  for (int a = 0; a < 3; ++a) {
    const int n = a == 0 ? d.x : (a == 1 ? d.y : d.z);
    bounds[0][a] = static_cast<float>(o[a]);
    bounds[1][a] = static_cast<float>(o[a] + h * (n - 1));
  }
  const std::vector<scan::AlignedScan> scans = scan::load_scans(kBunnyConf);
  const ReconstructOptions defaults;
  const volume::Volume ours = merge::merge_scans(scans, {.voxel_size_m = h,
                                                         .ramp_voxels = ramp_voxels_for({.voxel_size_m = h}),
                                                         .carve_margin_voxels = defaults.carve_margin_voxels,
                                                         .bounds_m = bounds});
  const Dims od = ours.dims();
  ASSERT_GE(od.x, d.x);
  ASSERT_GE(od.y, d.y);
  ASSERT_GE(od.z, d.z);
  for (int a = 0; a < 3; ++a) ASSERT_NEAR(ours.origin_m()[a], o[a], 1e-6 * h) << a;

  // counts[vrip state][our state]
  std::array<std::array<std::int64_t, 3>, 3> counts{};
  std::vector<volume::State> a(static_cast<std::size_t>(d.x)), b(static_cast<std::size_t>(od.x));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      v.encoded_line(y, z).decode_states(a);
      ours.encoded_line(y, z).decode_states(b);
      for (int x = 0; x < d.x; ++x) ++counts[static_cast<int>(a[x])][static_cast<int>(b[x])];
    }
  constexpr std::array<const char*, 3> kNames{"EMPTY", "UNSEEN", "SEEN"};
  std::array<double, 3> agreement{};
  std::int64_t same = 0, total = 0;
  for (int s = 0; s < 3; ++s) {
    std::int64_t row = 0;
    for (int t = 0; t < 3; ++t) row += counts[s][t];
    agreement[s] = row ? static_cast<double>(counts[s][s]) / static_cast<double>(row) : 0.0;
    same += counts[s][s];
    total += row;
    std::printf("VRIP %-6s %9lld voxels: holefill EMPTY %9lld, UNSEEN %9lld, SEEN %9lld; agreement %.4f\n", kNames[s],
                static_cast<long long>(row), static_cast<long long>(counts[s][0]), static_cast<long long>(counts[s][1]),
                static_cast<long long>(counts[s][2]), agreement[s]);
  }
  const double overall = static_cast<double>(same) / static_cast<double>(total);
  std::printf("overall agreement %.4f\n", overall);
  RecordProperty("agreement_empty", std::to_string(agreement[0]));
  RecordProperty("agreement_unseen", std::to_string(agreement[1]));
  RecordProperty("agreement_seen", std::to_string(agreement[2]));
  EXPECT_GT(agreement[0], kMinAgreementEmpty);
  EXPECT_GT(agreement[1], kMinAgreementUnseen);
  EXPECT_GT(agreement[2], kMinAgreementSeen);
  EXPECT_GT(overall, kMinAgreementOverall);
}

TEST_F(VriBunny, DefaultFillOfVripsVolumeIsClosedGenusZero) {
  const ReconstructResult r = reconstruct_volume(*vri_, {.voxel_size_m = vri_->voxel_size_m()});
  EXPECT_TRUE(r.report.is_closed);
  EXPECT_TRUE(r.report.is_manifold);
  ASSERT_TRUE(r.report.genus.has_value());
  EXPECT_EQ(*r.report.genus, 0);
  EXPECT_EQ(r.report.components, 1u);
}

}  // namespace
}  // namespace holefill::pipeline
