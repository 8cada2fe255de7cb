// Real-data regression: the bundled Stanford bunny (10 Cyberware scans,
// courtesy of the Stanford Computer Graphics Laboratory) reconstructed at a
// coarse 2 mm voxel with the default options, against the stored baseline
// tests/pipeline/bunny_baseline.json. The integers of the topology must match
// exactly; the scan-to-mesh distances and the invented fraction may not grow
// by more than 10 %. The baseline changes only by running
// scripts/update_bunny_baseline.sh and committing the result for review.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "pipeline/pipeline.h"

namespace holefill::pipeline {
namespace {

const std::filesystem::path kBunnyConf = HOLEFILL_DATA_DIR "/bunny/scans/bun.conf";
constexpr const char* kBaselinePath = HOLEFILL_BUNNY_BASELINE;
constexpr const char* kHowToUpdate =
    "\nIf this change of the bunny reconstruction is intended, run scripts/update_bunny_baseline.sh "
    "(it rewrites tests/pipeline/bunny_baseline.json from `holefill reconstruct --voxel 2mm --evaluate "
    "--json`) and commit the new baseline for review.";
// Allowed growth of the distances and of the invented fraction over the baseline.
constexpr double kSlack = 1.10;

struct Baseline {
  double voxel_m = 0;
  std::string recipe, fill;
  bool closed = false, manifold = false;
  std::int64_t genus = -1;
  std::size_t components = 0, boundary_loops = 0;
  double p90_m = 0, p99_m = 0, invented_fraction = 0;
};

Baseline read_baseline() {
  std::ifstream in(kBaselinePath);
  if (!in) throw std::runtime_error(std::string("cannot read ") + kBaselinePath + kHowToUpdate);
  const nlohmann::json j = nlohmann::json::parse(in);
  Baseline b;
  b.voxel_m = j.at("voxel_m").get<double>();
  b.recipe = j.at("recipe").get<std::string>();
  b.fill = j.at("fill").get<std::string>();
  const auto& t = j.at("topology");
  b.closed = t.at("closed").get<bool>();
  b.manifold = t.at("manifold").get<bool>();
  b.genus = t.at("genus").get<std::int64_t>();
  b.components = t.at("components").get<std::size_t>();
  b.boundary_loops = t.at("boundary_loops").get<std::size_t>();
  b.p90_m = j.at("scan_to_mesh_m").at("p90").get<double>();
  b.p99_m = j.at("scan_to_mesh_m").at("p99").get<double>();
  b.invented_fraction = j.at("invented_fraction").get<double>();
  return b;
}

ReconstructOptions bunny_options(double voxel_m) {
  ReconstructOptions opts;  // the defaults, as `holefill reconstruct` uses them
  opts.voxel_size_m = voxel_m;
  opts.evaluate = true;
  return opts;
}

// Read and computed once per process (ctest runs each test alone; run the
// binary itself to share the reconstruction). A missing or malformed
// baseline fails the test with the message of the exception.
const Baseline& baseline() {
  static const Baseline b = read_baseline();
  return b;
}

const ReconstructResult& default_result() {
  static const ReconstructResult r = reconstruct(kBunnyConf, bunny_options(baseline().voxel_m));
  return r;
}

TEST(PipelineBunny, BaselineWasMadeWithTheLibraryDefaults) {
  const ReconstructOptions defaults;
  EXPECT_EQ(baseline().recipe, defaults.recipe) << kHowToUpdate;
  EXPECT_EQ(baseline().fill, name(defaults.filler)) << kHowToUpdate;
  EXPECT_DOUBLE_EQ(baseline().voxel_m, 0.002) << kHowToUpdate;
}

TEST(PipelineBunny, DefaultTopologyMatchesTheBaseline) {
  const mesh::TopologyReport& r = default_result().report;
  EXPECT_EQ(default_result().scans, 10u);
  EXPECT_EQ(r.is_closed, baseline().closed) << kHowToUpdate;
  EXPECT_EQ(r.is_manifold, baseline().manifold) << kHowToUpdate;
  EXPECT_EQ(r.genus.value_or(-1), baseline().genus) << kHowToUpdate;
  EXPECT_EQ(r.components, baseline().components) << kHowToUpdate;
  EXPECT_EQ(r.boundary_loops, baseline().boundary_loops) << kHowToUpdate;
  // Whatever the baseline says, the default must give a closed manifold.
  EXPECT_TRUE(r.is_closed);
  EXPECT_TRUE(r.is_manifold);
  std::printf("  bunny 2 mm default: genus %lld, %zu components, %zu boundary loops, %zu faces; %.2f s\n",
              static_cast<long long>(r.genus.value_or(-1)), r.components, r.boundary_loops, r.faces,
              default_result().timings.total_s);
}

TEST(PipelineBunny, DefaultFidelityIsWithinTheBaseline) {
  ASSERT_TRUE(default_result().scan_to_mesh.has_value());
  ASSERT_TRUE(default_result().invented.has_value());
  const eval::PointToMesh& d = *default_result().scan_to_mesh;
  EXPECT_LE(d.p90_m, baseline().p90_m * kSlack + 1e-9) << kHowToUpdate;
  EXPECT_LE(d.p99_m, baseline().p99_m * kSlack + 1e-9) << kHowToUpdate;
  EXPECT_LE(default_result().invented->fraction, baseline().invented_fraction * kSlack + 1e-6) << kHowToUpdate;
  // A fit this far off would mean the baseline itself is wrong: at 2 mm the
  // scan points lie within a voxel of the mesh.
  EXPECT_LT(d.p90_m, baseline().voxel_m);
  std::printf("  bunny 2 mm default: scan to mesh p90 %.3f mm, p99 %.3f mm; invented %.2f %%\n", d.p90_m * 1e3,
              d.p99_m * 1e3, 100 * default_result().invented->fraction);
}

TEST(PipelineBunny, VripIsClosedButHasLargerGenusAndInventsFarMore) {
  ReconstructOptions opts = bunny_options(baseline().voxel_m);
  opts.filler = Filler::kVrip;
  opts.recipe = "none";
  const ReconstructResult vrip = reconstruct(kBunnyConf, opts);
  EXPECT_TRUE(vrip.report.is_closed);
  EXPECT_TRUE(vrip.report.is_manifold);
  ASSERT_TRUE(vrip.report.genus.has_value());
  ASSERT_TRUE(default_result().report.genus.has_value());
  EXPECT_GT(*vrip.report.genus, *default_result().report.genus + 5);
  ASSERT_TRUE(vrip.invented.has_value());
  EXPECT_GT(vrip.invented->fraction, 3 * default_result().invented->fraction);
  std::printf("  bunny 2 mm vrip: genus %lld, %zu components, invented %.2f %% (default %.2f %%); %.2f s\n",
              static_cast<long long>(*vrip.report.genus), vrip.report.components, 100 * vrip.invented->fraction,
              100 * default_result().invented->fraction, vrip.timings.total_s);
}

}  // namespace
}  // namespace holefill::pipeline
