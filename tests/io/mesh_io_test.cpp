// Mesh-level I/O: reading real and hand-made meshes, fan triangulation,
// PLY/OBJ writers, and the no-partial-output guarantee.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "io/io.h"
#include "io_test_util.h"

namespace holefill::io {
namespace {

// A unit tetrahedron with awkward coordinates that only a shortest
// round-trip float format reproduces exactly.
Mesh tetrahedron() {
  Mesh m;
  m.positions = {{0.1f, -0.0378297f, 1e-30f}, {1, 0, 0}, {0, 1.0f / 3.0f, 0}, {0, 0, 12345.678f}};
  m.triangles = {{{0, 2, 1}}, {{0, 1, 3}}, {{1, 2, 3}}, {{0, 3, 2}}};
  return m;
}

void expect_same_mesh(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.triangles, b.triangles);
}

bool folder_has_only(const std::filesystem::path& dir, std::size_t files) {
  return static_cast<std::size_t>(
             std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator())) == files;
}

TEST(IoMesh, ReadsZipperedBunny) {
  const Mesh mesh = read_mesh(HOLEFILL_DATA_DIR "/bunny/reconstruction/bun_zipper.ply");
  EXPECT_EQ(mesh.vertex_count(), 35947u);
  EXPECT_EQ(mesh.face_count(), 69451u);
  EXPECT_EQ(mesh.positions[0], (Vec3f{-0.0378297f, 0.12794f, 0.00447467f}));
  // The file's last face is "3 17277 17346 17345".
  EXPECT_EQ(mesh.triangles.back(), (std::array<std::uint32_t, 3>{17277, 17346, 17345}));
}

TEST(IoMesh, RangeScanReadsAsPointSet) {
  const Mesh mesh = read_mesh(HOLEFILL_DATA_DIR "/bunny/scans/bun000.ply");
  EXPECT_EQ(mesh.vertex_count(), 40256u);
  EXPECT_EQ(mesh.face_count(), 0u);
}

TEST(IoMesh, TriangulatesPolygonsAsFans) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 6\nproperty double x\nproperty double y\nproperty double z\n"
      "property uchar red\nelement face 3\nproperty list uchar uint vertex_index\nend_header\n"
      "0 0 0 1\n1 0 0 1\n1 1 0 1\n0 1 0 1\n0.5 2 0 1\n0 0 1 1\n4 0 1 2 3\n5 0 1 2 4 3\n3 0 1 5\n";
  const Mesh mesh = mesh_from_ply(parse_ply(test::as_bytes(text), "poly.ply"), "poly.ply");
  const std::vector<std::array<std::uint32_t, 3>> expected = {{0, 1, 2}, {0, 2, 3}, {0, 1, 2},
                                                              {0, 2, 4}, {0, 4, 3}, {0, 1, 5}};
  EXPECT_EQ(mesh.triangles, expected);
  EXPECT_EQ(mesh.positions[4], (Vec3f{0.5f, 2, 0}));
}

class IoMeshPlyRoundTrip : public ::testing::TestWithParam<PlyFormat> {};

TEST_P(IoMeshPlyRoundTrip, IsExact) {
  const auto path = test::scratch_dir() / "tet.ply";
  write_mesh_ply(tetrahedron(), path, {.format = GetParam()});
  EXPECT_EQ(read_ply(path).format, GetParam());
  expect_same_mesh(tetrahedron(), read_mesh(path));
}

INSTANTIATE_TEST_SUITE_P(Io, IoMeshPlyRoundTrip,
                         ::testing::Values(PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian,
                                           PlyFormat::kBinaryBigEndian));

TEST(IoMesh, PlyDefaultsToBinaryLittleEndian) {
  const auto path = test::scratch_dir() / "tet.ply";
  write_mesh_ply(tetrahedron(), path);
  const std::string text = test::read_text(path);
  EXPECT_EQ(text.rfind("ply\nformat binary_little_endian 1.0\nelement vertex 4\n", 0), 0u);
  EXPECT_NE(text.find("property list uchar int vertex_indices\nend_header\n"), std::string::npos);
  const std::size_t header = text.find("end_header\n") + 11;
  EXPECT_EQ(text.size() - header, 4u * 12u + 4u * 13u);
}

TEST(IoMesh, ZipperedBunnyRoundTripsThroughBinaryPly) {
  const Mesh bunny = read_mesh(HOLEFILL_DATA_DIR "/bunny/reconstruction/bun_zipper.ply");
  const auto path = test::scratch_dir() / "bunny.ply";
  write_mesh(bunny, path);
  expect_same_mesh(bunny, read_mesh(path));
}

TEST(IoMesh, WritesObjOneBased) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1.5f, 0, 0}, {0, -0.25f, 0.1f}};
  m.triangles = {{{0, 1, 2}}};
  const auto path = test::scratch_dir() / "tri.obj";
  write_mesh_obj(m, path);
  EXPECT_EQ(test::read_text(path), "v 0 0 0\nv 1.5 0 0\nv 0 -0.25 0.1\nf 1 2 3\n");
}

TEST(IoMesh, WriteMeshChoosesFormatByExtensionIgnoringCase) {
  const auto dir = test::scratch_dir();
  write_mesh(tetrahedron(), dir / "a.PLY", {.format = PlyFormat::kAscii});
  write_mesh(tetrahedron(), dir / "b.Obj");
  EXPECT_EQ(test::read_text(dir / "a.PLY").rfind("ply\nformat ascii 1.0\n", 0), 0u);
  EXPECT_EQ(test::read_text(dir / "b.Obj").rfind("v 0.1 ", 0), 0u);
}

TEST(IoMesh, WriteMeshRejectsUnknownExtension) {
  const auto dir = test::scratch_dir();
  test::expect_input_error([&] { write_mesh(tetrahedron(), dir / "a.xyz"); },
                           {"a.xyz: unknown mesh file extension '.xyz' (use .ply, .obj, .off or .stl)"});
  EXPECT_TRUE(folder_has_only(dir, 0));
}

TEST(IoMesh, FailedWriteToMissingFolderLeavesNoFile) {
  const auto dir = test::scratch_dir();
  EXPECT_THROW(write_mesh(tetrahedron(), dir / "missing" / "a.ply"), IoError);
  EXPECT_TRUE(folder_has_only(dir, 0));
}

TEST(IoMesh, WriteRejectsOutOfRangeIndexAndLeavesNoFile) {
  Mesh m = tetrahedron();
  m.triangles.push_back({0, 1, 4});
  const auto dir = test::scratch_dir();
  test::expect_input_error([&] { write_mesh_ply(m, dir / "bad.ply"); },
                           {"bad.ply: face 4: vertex index 4 >= vertex count 4"});
  test::expect_input_error([&] { write_mesh_obj(m, dir / "bad.obj"); }, {"bad.obj: face 4"});
  EXPECT_TRUE(folder_has_only(dir, 0));
}

TEST(IoMesh, WriteRejectsNonFinitePosition) {
  Mesh m = tetrahedron();
  m.positions[2].y = std::numeric_limits<float>::infinity();
  const auto dir = test::scratch_dir();
  test::expect_input_error([&] { write_mesh_ply(m, dir / "bad.ply"); }, {"bad.ply: vertex 2: position not finite"});
  EXPECT_TRUE(folder_has_only(dir, 0));
}

TEST(IoPlyWrite, ValueFailingMidWriteLeavesOldFileUntouchedAndNoTemporary) {
  const auto dir = test::scratch_dir();
  const auto path = dir / "keep.ply";
  write_mesh_ply(tetrahedron(), path, {.format = PlyFormat::kAscii});
  const std::string before = test::read_text(path);

  PlyData data;
  PlyElement e;
  e.name = "v";
  e.count = 2;
  PlyProperty p;
  p.name = "c";
  p.type = PlyType::kUInt8;
  p.values = {1, 300};  // the second value does not fit uchar
  e.properties.push_back(p);
  data.elements.push_back(e);
  test::expect_input_error([&] { write_ply(data, path, PlyFormat::kBinaryLittleEndian); },
                           {"keep.ply: element v 1, property c: value 300", "uchar"});
  EXPECT_EQ(test::read_text(path), before);
  EXPECT_TRUE(folder_has_only(dir, 1));
}

TEST(IoPlyWrite, RejectsInconsistentListOffsets) {
  PlyData data;
  PlyElement e;
  e.name = "face";
  e.count = 2;
  PlyProperty p;
  p.name = "vertex_indices";
  p.is_list = true;
  p.type = PlyType::kInt32;
  p.values = {0, 1, 2};
  p.offsets = {0, 3};  // needs count + 1 = 3 entries
  e.properties.push_back(p);
  data.elements.push_back(e);
  const auto dir = test::scratch_dir();
  test::expect_input_error([&] { write_ply(data, dir / "o.ply", PlyFormat::kAscii); },
                           {"o.ply: element face, property vertex_indices: offsets"});
  EXPECT_TRUE(folder_has_only(dir, 0));
}

}  // namespace
}  // namespace holefill::io
