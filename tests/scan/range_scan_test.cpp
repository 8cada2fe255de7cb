#include <gtest/gtest.h>

#include <string>

#include "scan/scan.h"
#include "scan_test_util.h"

namespace holefill::scan {
namespace {

const std::filesystem::path kBunnyScans = std::filesystem::path(HOLEFILL_DATA_DIR) / "bunny" / "scans";

// A tiny ascii range scan: `header_extra` goes among the obj_info lines,
// `cells` is the range_grid body (one cell a line).
std::string tiny_ply(const std::string& obj_info, int vertices, const std::string& vertex_body, int cells,
                     const std::string& cell_body) {
  return "ply\nformat ascii 1.0\n" + obj_info + "element vertex " + std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement range_grid " + std::to_string(cells) +
         "\nproperty list uchar int vertex_indices\nend_header\n" + vertex_body + cell_body;
}

const std::string kSizes = "obj_info num_cols 2\nobj_info num_rows 2\n";
const std::string kThreeVertices = "0 0 0\n1 0 0\n0 1 0\n";

std::string error_of(const std::filesystem::path& path) {
  try {
    read_range_scan(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ScanReadRangeScan, ReadsTheBunnyScanGridAndPoints) {
  const RangeScan s = read_range_scan(kBunnyScans / "bun000.ply");
  EXPECT_EQ(s.name, "bun000.ply");
  EXPECT_EQ(s.cols, 512);
  EXPECT_EQ(s.rows, 400);
  EXPECT_EQ(s.points.size(), 40256u);
  ASSERT_EQ(s.grid.size(), 512u * 400u);
  std::size_t valid = 0;
  for (std::int32_t i : s.grid) valid += i >= 0;
  EXPECT_EQ(valid, s.points.size());
  EXPECT_TRUE(s.confidence.empty());
}

TEST(ScanReadRangeScan, ReadsATinyScan) {
  testing::TempDir dir("rs");
  testing::write_text(dir / "t.ply", tiny_ply(kSizes, 3, kThreeVertices, 4, "1 0\n0\n1 2\n1 1\n"));
  const RangeScan s = read_range_scan(dir / "t.ply");
  EXPECT_EQ(s.cols, 2);
  EXPECT_EQ(s.rows, 2);
  EXPECT_EQ(s.grid, (std::vector<std::int32_t>{0, -1, 2, 1}));
  EXPECT_EQ(s.points[1], (Vec3f{1, 0, 0}));
}

TEST(ScanReadRangeScan, GridCountDisagreeingWithColsTimesRowsNamesBoth) {
  testing::TempDir dir("rs");
  testing::write_text(dir / "t.ply", tiny_ply(kSizes, 3, kThreeVertices, 3, "1 0\n0\n1 2\n"));
  EXPECT_EQ(error_of(dir / "t.ply"),
            "t.ply: element range_grid has 3 cells, but obj_info num_cols * num_rows = 2 * 2 = 4");
}

TEST(ScanReadRangeScan, IndexBeyondVertexCountNamesRowAndCol) {
  testing::TempDir dir("rs");
  testing::write_text(dir / "t.ply", tiny_ply(kSizes, 3, kThreeVertices, 4, "1 0\n0\n1 7\n1 1\n"));
  EXPECT_EQ(error_of(dir / "t.ply"), "t.ply: range_grid row 1, col 0: vertex 7 >= vertex count 3");
}

TEST(ScanReadRangeScan, CellWithTwoIndicesIsAnError) {
  testing::TempDir dir("rs");
  testing::write_text(dir / "t.ply", tiny_ply(kSizes, 3, kThreeVertices, 4, "1 0\n2 1 2\n0\n0\n"));
  EXPECT_EQ(error_of(dir / "t.ply"), "t.ply: range_grid row 0, col 1: 2 vertex indices (at most 1 allowed)");
}

TEST(ScanReadRangeScan, VertexInTwoCellsIsAnError) {
  testing::TempDir dir("rs");
  testing::write_text(dir / "t.ply", tiny_ply(kSizes, 3, kThreeVertices, 4, "1 0\n1 0\n0\n0\n"));
  EXPECT_EQ(error_of(dir / "t.ply"), "t.ply: range_grid row 0, col 1: vertex 0 already belongs to another cell");
}

TEST(ScanReadRangeScan, MissingNumColsIsAnError) {
  testing::TempDir dir("rs");
  testing::write_text(dir / "t.ply", tiny_ply("obj_info num_rows 2\n", 3, kThreeVertices, 4, "1 0\n0\n0\n0\n"));
  EXPECT_EQ(error_of(dir / "t.ply"), "t.ply: obj_info num_cols missing");
}

TEST(ScanReadRangeScan, NonNumericNumRowsIsAnError) {
  testing::TempDir dir("rs");
  testing::write_text(dir / "t.ply",
                      tiny_ply("obj_info num_cols 2\nobj_info num_rows two\n", 3, kThreeVertices, 4, "1 0\n0\n0\n0\n"));
  EXPECT_EQ(error_of(dir / "t.ply"), "t.ply: obj_info num_rows: 'two' is not a positive integer");
}

TEST(ScanReadRangeScan, MissingRangeGridIsAnError) {
  testing::TempDir dir("rs");
  testing::write_text(dir / "t.ply", "ply\nformat ascii 1.0\n" + kSizes +
                                         "element vertex 1\nproperty float x\nproperty float y\n"
                                         "property float z\nend_header\n0 0 0\n");
  EXPECT_EQ(error_of(dir / "t.ply"), "t.ply: no element range_grid");
}

RangeScan with_confidence() {
  RangeScan s = testing::grid_scan(3, 2, 0.5f, 0.25f, [](int c, int r) { return 0.1f * c - r; }, {4});
  s.confidence = {0.5f, 1.0f, 0.0f, 0.25f, 0.75f};
  return s;
}

void expect_same_scan(const RangeScan& a, const RangeScan& b) {
  EXPECT_EQ(a.cols, b.cols);
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_EQ(a.grid, b.grid);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.confidence, b.confidence);
}

TEST(ScanWriteRangeScan, BinaryRoundTripsExactly) {
  testing::TempDir dir("rs");
  const RangeScan s = with_confidence();
  write_range_scan(s, dir / "s.ply", ScanFormat::kBinary);
  expect_same_scan(read_range_scan(dir / "s.ply"), s);
}

TEST(ScanWriteRangeScan, AsciiRoundTripsExactly) {
  testing::TempDir dir("rs");
  const RangeScan s = with_confidence();
  write_range_scan(s, dir / "s.ply", ScanFormat::kAscii);
  expect_same_scan(read_range_scan(dir / "s.ply"), s);
}

TEST(ScanWriteRangeScan, InconsistentGridIsAnError) {
  testing::TempDir dir("rs");
  RangeScan s = with_confidence();
  s.grid[0] = 99;
  EXPECT_THROW(write_range_scan(s, dir / "s.ply"), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "s.ply"));
}

}  // namespace
}  // namespace holefill::scan
