// The caps of objects that stood on a turntable (fill::smooth_caps, the
// planar rule): a cylinder, a box and a statue on a plinth, scanned from a
// raised ring and from above with a table that blocks every line of sight
// below their bottom and returns no points, as statue scans are cleaned.
// The bottom is then a hole with a sharp, planar rim and no carving under
// it; its true fill is the table's plane. Faired as a curved cap it comes
// out domed, several millimetres below the plane, unless the bounds hold it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "pipeline/pipeline.h"
#include "synthetic_scans.h"

namespace holefill::pipeline {
namespace {

using testing::ScanSetup;
using testing::Scene;
using testing::TempDir;

constexpr double kVoxelM = 0.001;

struct Bottom {
  double mean_m = 0, max_m = 0;  // |y - table| over the bottom's vertices
  std::size_t vertices = 0;
};

// The vertices of the bottom face (more than 3 mm inside the walls, below
// 3 mm above the table) and their distance to the table's plane.
Bottom bottom_error(const Mesh& mesh, const shapes::Shape& shape, float table_y) {
  Bottom b;
  double sum = 0;
  for (const Vec3f& p : mesh.positions) {
    if (p.y > table_y + 0.003f) continue;
    if (!(shape.value({p.x, table_y + 0.005f, p.z}) < -0.003f)) continue;
    const double d = std::abs(static_cast<double>(p.y - table_y));
    sum += d;
    b.max_m = std::max(b.max_m, d);
    ++b.vertices;
  }
  if (b.vertices > 0) b.mean_m = sum / static_cast<double>(b.vertices);
  return b;
}

struct TableRun {
  ReconstructResult result;
  Bottom bottom;
};

TableRun reconstruct_on_table(const Scene& scene, fill::CapRule rule) {
  const TempDir dir;
  const ScanSetup setup{
      .mesh_voxel_m = 0.0005f, .views = 10, .spacing_m = 0.0005f, .turntable_height_m = 0.0f, .elevation_deg = 20};
  const testing::WrittenScans scans = testing::write_scene_scans(scene, setup, dir.path());
  const Mesh truth = shapes::shape_mesh(scene.shape, setup.mesh_voxel_m);
  const float table_y = bounding_box(truth.positions)[0].y;
  ReconstructOptions opts;
  opts.voxel_size_m = kVoxelM;
  opts.caps.rule = rule;
  TableRun run{.result = reconstruct(scans.conf, opts), .bottom = {}};
  run.bottom = bottom_error(run.result.mesh, scene.shape, table_y);
  return run;
}

class PipelineTurntable : public ::testing::TestWithParam<shapes::Kind> {};

TEST_P(PipelineTurntable, BottomIsTheTablesPlaneNotADome) {
  const shapes::Kind kind = GetParam();
  const Scene scene{.shape = {.kind = kind, .center = {0.0f, 0.0f, 0.0f}, .scale = 0.05f}};
  const TableRun planar = reconstruct_on_table(scene, fill::CapRule::kAuto);
  const TableRun curved = reconstruct_on_table(scene, fill::CapRule::kCurved);
  std::printf(
      "  %s on a table at 1 mm: bottom mean / max: planar rule %.2f / %.2f mm (%zu vertices), "
      "curved %.2f / %.2f mm\n",
      std::string(shapes::name(kind)).c_str(), planar.bottom.mean_m * 1e3, planar.bottom.max_m * 1e3,
      planar.bottom.vertices, curved.bottom.mean_m * 1e3, curved.bottom.max_m * 1e3);
  for (const TableRun* run : {&planar, &curved}) {
    EXPECT_TRUE(run->result.report.is_closed);
    EXPECT_EQ(run->result.report.genus.value_or(-1), 0);
    EXPECT_EQ(run->result.report.components, 1u);
  }
  ASSERT_GT(planar.bottom.vertices, 100u);
  // Faired as a curved cap the bottom would dome (7 to 11 mm below the table
  // for the cylinder, before the bounds): the observed box holds even
  // --caps curved within two voxels of what was seen, as the surface does
  // not curve toward closing.
  EXPECT_LT(curved.bottom.max_m, 2.5 * kVoxelM);
  // The goal: flat within half a voxel on average, 1.5 voxels at most.
  EXPECT_LT(planar.bottom.mean_m, 0.5 * kVoxelM);
  EXPECT_LT(planar.bottom.max_m, 1.5 * kVoxelM);
  // The largest cap is the bottom, and it says why it is planar.
  ASSERT_TRUE(planar.result.caps.has_value());
  ASSERT_FALSE(planar.result.caps->list.empty());
  const fill::CapReport& largest = planar.result.caps->list.front();
  EXPECT_EQ(largest.shape, fill::CapShape::kPlanar) << largest.reason;
  EXPECT_GT(largest.rim_angle_deg, 60);
  EXPECT_LT(std::abs(largest.turn), 0.3);
}

INSTANTIATE_TEST_SUITE_P(Solids, PipelineTurntable,
                         ::testing::Values(shapes::Kind::kCylinder, shapes::Kind::kBox, shapes::Kind::kStatue),
                         [](const ::testing::TestParamInfo<shapes::Kind>& info) {
                           return std::string(shapes::name(info.param));
                         });

}  // namespace
}  // namespace holefill::pipeline
