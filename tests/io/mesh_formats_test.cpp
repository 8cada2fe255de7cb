// The OBJ, OFF and STL readers and writers: round trips (exact where the
// format keeps the vertex list, same topology and same triangles by position
// for STL), the syntax each reader accepts, and every class of error with
// its exact message.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "io/io.h"
#include "io_test_util.h"
#include "mesh/mesh.h"

namespace holefill::io {
namespace {

const std::filesystem::path kBunny = HOLEFILL_DATA_DIR "/bunny/reconstruction/bun_zipper.ply";

Mesh tetrahedron() {
  Mesh m;
  m.positions = {{0.1f, -0.0378297f, 1e-30f}, {1, 0, 0}, {0, 1.0f / 3.0f, 0}, {0, 0, 12345.678f}};
  m.triangles = {{{0, 2, 1}}, {{0, 1, 3}}, {{1, 2, 3}}, {{0, 3, 2}}};
  return m;
}

// The triangles as position triples, each rotated to start at its smallest
// corner (orientation kept), sorted: equal for meshes that differ only in
// vertex numbering.
std::vector<std::array<std::array<float, 3>, 3>> by_position(const Mesh& m) {
  std::vector<std::array<std::array<float, 3>, 3>> out;
  for (const auto& t : m.triangles) {
    std::array<std::array<float, 3>, 3> c{};
    for (int k = 0; k < 3; ++k) c[k] = {m.positions[t[k]].x, m.positions[t[k]].y, m.positions[t[k]].z};
    std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
    out.push_back(c);
  }
  std::sort(out.begin(), out.end());
  return out;
}

void expect_same_report(const mesh::TopologyReport& a, const mesh::TopologyReport& b) {
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.edges, b.edges);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.components, b.components);
  EXPECT_EQ(a.boundary_loops, b.boundary_loops);
  EXPECT_EQ(a.nonmanifold_edges, b.nonmanifold_edges);
  EXPECT_EQ(a.nonmanifold_vertices, b.nonmanifold_vertices);
  EXPECT_EQ(a.is_closed, b.is_closed);
  EXPECT_EQ(a.genus, b.genus);
}

std::string error_of(MeshFormat format, const std::string& text, const char* name) {
  try {
    (void)parse_mesh(test::as_bytes(text), format, name);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// ---------------------------------------------------------------- dispatch

TEST(IoMeshFormats, FormatComesFromTheExtensionInAnyCase) {
  EXPECT_EQ(mesh_format_of("a/b.PLY"), MeshFormat::kPly);
  EXPECT_EQ(mesh_format_of("b.Obj"), MeshFormat::kObj);
  EXPECT_EQ(mesh_format_of("b.off"), MeshFormat::kOff);
  EXPECT_EQ(mesh_format_of("b.sTl"), MeshFormat::kStl);
  EXPECT_EQ(mesh_format_of("b.xyz"), std::nullopt);
  EXPECT_EQ(mesh_format_of("noext"), std::nullopt);
}

TEST(IoMeshFormats, ReadMeshRefusesAnUnknownExtensionNamingIt) {
  test::expect_input_error([] { (void)read_mesh("m.xyz"); },
                           {"m.xyz: unknown mesh file extension '.xyz' (use .ply, .obj, .off or .stl)"});
}

class IoMeshFormatsRoundTrip : public ::testing::TestWithParam<std::string> {};

// OBJ, OFF and PLY keep the vertex list: the mesh comes back exactly.
TEST_P(IoMeshFormatsRoundTrip, TetrahedronComesBackExactly) {
  const auto path = test::scratch_dir() / ("tet" + GetParam());
  write_mesh(tetrahedron(), path);
  const Mesh back = read_mesh(path);
  EXPECT_EQ(back.positions, tetrahedron().positions);
  EXPECT_EQ(back.triangles, tetrahedron().triangles);
}

INSTANTIATE_TEST_SUITE_P(Io, IoMeshFormatsRoundTrip, ::testing::Values(".ply", ".obj", ".off", ".OFF", ".Obj"));

TEST(IoMeshFormats, StlRoundTripsBinaryAndAsciiWeldedToTheSameMesh) {
  const auto dir = test::scratch_dir();
  for (const bool ascii : {false, true}) {
    const auto path = dir / (ascii ? "tet_ascii.stl" : "tet.stl");
    write_mesh(tetrahedron(), path, {.stl_ascii = ascii});
    const std::string text = test::read_text(path);
    EXPECT_EQ(text.size() == 84 + 4 * 50, !ascii) << text.size();
    const Mesh back = read_mesh(path);
    // Welded back to 4 vertices, numbered by first appearance: 0, 2, 1, 3.
    EXPECT_EQ(back.vertex_count(), 4u);
    EXPECT_EQ(by_position(back), by_position(tetrahedron()));
    EXPECT_EQ(back.triangles[0], (std::array<std::uint32_t, 3>{0, 1, 2}));
    EXPECT_TRUE(mesh::topology_report(back).is_closed);
    expect_same_report(mesh::topology_report(back), mesh::topology_report(tetrahedron()));
  }
}

// The zippered bunny (35947 vertices, 69451 faces, holes in its base) keeps
// its topology report through every format; STL by welding.
TEST(IoMeshFormats, BunnyKeepsItsTopologyThroughEveryFormat) {
  const Mesh bunny = read_mesh(kBunny);
  const mesh::TopologyReport expected = mesh::topology_report(bunny);
  const auto dir = test::scratch_dir();
  for (const std::string ext : {".obj", ".off", ".stl"}) {
    SCOPED_TRACE(ext);
    write_mesh(bunny, dir / ("bunny" + ext));
    const Mesh back = read_mesh(dir / ("bunny" + ext));
    expect_same_report(mesh::topology_report(back), expected);
    EXPECT_EQ(by_position(back), by_position(bunny));
    if (ext != ".stl") {
      EXPECT_EQ(back.positions, bunny.positions);
      EXPECT_EQ(back.triangles, bunny.triangles);
    }
  }
}

TEST(IoMeshFormats, PlyCarriesAPerVertexQualityExactly) {
  const auto dir = test::scratch_dir();
  const std::vector<float> quality = {0.5f, 0.0f, 1e-3f, 7.25f};
  for (const PlyFormat format : {PlyFormat::kAscii, PlyFormat::kBinaryBigEndian}) {
    write_mesh(tetrahedron(), dir / "q.ply", {.format = format, .vertex_quality = quality});
    const PlyData data = read_ply(dir / "q.ply");
    const PlyProperty* q = data.find("vertex")->find("quality");
    ASSERT_NE(q, nullptr);
    EXPECT_EQ(q->type, PlyType::kFloat32);
    EXPECT_EQ(q->values, (std::vector<double>{0.5, 0.0, static_cast<double>(1e-3f), 7.25}));
    EXPECT_EQ(read_mesh(dir / "q.ply").positions, tetrahedron().positions);
  }
  test::expect_input_error(
      [&] { write_mesh(tetrahedron(), dir / "bad.ply", {.vertex_quality = std::span(quality).first(3)}); },
      {"bad.ply: 3 quality values for 4 vertices"});
  test::expect_input_error([&] { write_mesh(tetrahedron(), dir / "q.obj", {.vertex_quality = quality}); },
                           {"q.obj: per-vertex quality is written to PLY only"});
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.ply"));
  EXPECT_FALSE(std::filesystem::exists(dir / "q.obj"));
}

// The fuzzer's seeds stay valid meshes (fuzz/seeds/fuzz_mesh: the first
// byte picks OBJ, OFF or STL, as in fuzz/fuzz_mesh.cpp).
TEST(IoMeshFormats, EveryFuzzSeedParses) {
  constexpr MeshFormat kFormats[] = {MeshFormat::kObj, MeshFormat::kOff, MeshFormat::kStl};
  std::size_t seeds = 0;
  for (const auto& entry : std::filesystem::directory_iterator(HOLEFILL_DATA_DIR "/../fuzz/seeds/fuzz_mesh")) {
    const std::string bytes = test::read_text(entry.path());
    ASSERT_FALSE(bytes.empty()) << entry.path();
    const Mesh m = parse_mesh(std::span(bytes).subspan(1), kFormats[static_cast<unsigned char>(bytes[0]) % 3],
                              entry.path().string());
    EXPECT_GE(m.face_count(), 1u) << entry.path();
    ++seeds;
  }
  EXPECT_GE(seeds, 4u);
}

// ---------------------------------------------------------------- OBJ

TEST(IoObj, ReadsCornerFormsNegativeIndicesAndPolygons) {
  const std::string text =
      "# a square and a triangle\r\n"
      "mtllib x.mtl\no square\ng a b\ns off\nusemtl red\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0 0.5 0.5 0.5\nv 0 2 0 2\n"  // colours; w = 2 halves the last
      "vt 0 0\nvt 1 0\nvn 0 0 1\n"
      "f 1/1/1 2/2/1 3//1 4/1\n"
      "f -4 -3 -1   # relative to the four so far\n"
      "l 1 2\np 3\n";
  const Mesh m = parse_obj(test::as_bytes(text), "m.obj");
  ASSERT_EQ(m.vertex_count(), 4u);
  EXPECT_EQ(m.positions[3], (Vec3f{0, 1, 0}));
  EXPECT_EQ(m.positions[2], (Vec3f{1, 1, 0}));
  const std::vector<std::array<std::uint32_t, 3>> expected = {{0, 1, 2}, {0, 2, 3}, {0, 1, 3}};
  EXPECT_EQ(m.triangles, expected);
}

TEST(IoObj, FacesMayNameVerticesDefinedLater) {
  const Mesh m = parse_obj(test::as_bytes("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"), "m.obj");
  EXPECT_EQ(m.face_count(), 1u);
}

TEST(IoObj, ErrorsNameTheFileLineAndWhat) {
  const auto obj = [](const std::string& text) { return error_of(MeshFormat::kObj, text, "m.obj"); };
  EXPECT_EQ(obj("v 0 0 0\nv 1 0\n"), "m.obj:2: vertex 2: 2 values, expected x y z [w] or x y z r g b [a]");
  EXPECT_EQ(obj("v 0 0 0\nv 1 x 0\n"), "m.obj:2: vertex 2: 'x' is not a number");
  EXPECT_EQ(obj("v 0 0 1e39\n"), "m.obj:1: vertex 1: '1e39' is out of range for float");
  EXPECT_EQ(obj("v 0 nan 0\n"), "m.obj:1: vertex 1: 'nan' is not finite");
  EXPECT_EQ(obj("v 0 0 0 0\n"), "m.obj:1: vertex 1: w is 0");
  EXPECT_EQ(obj("v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 9\nf 1 2 3\n"), "m.obj:5: face vertex index 9 > vertex count 3");
  EXPECT_EQ(obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n"),
            "m.obj:4: face corner '-4': vertex index -4 reaches before the first of 3 so far");
  EXPECT_EQ(obj("v 0 0 0\nf 1 0 1\n"), "m.obj:2: face corner '0': vertex index '0' is not a non-zero integer");
  EXPECT_EQ(obj("v 0 0 0\nf 1 1\n"), "m.obj:2: face has 2 vertices, a face needs at least 3");
  EXPECT_EQ(obj("v 0 0 0\nvt 0 0\nf 1/2 1/1 1/1\n"),
            "m.obj:3: face corner '1/2': texture index 2 > texture count 1 so far");
  EXPECT_EQ(obj("v 0 0 0\nf 1//1 1 1\n"), "m.obj:2: face corner '1//1': normal index 1 > normal count 0 so far");
  EXPECT_EQ(obj("v 0 0 0\nf 1/ 1 1\n"), "m.obj:2: face corner '1/' is not v, v/vt, v//vn or v/vt/vn");
  EXPECT_EQ(obj("v 0 0 0\ncurv 0 1 1 2\n"), "m.obj:2: free-form geometry ('curv') is not supported, only polygons");
  EXPECT_EQ(obj("v 0 0 0\nvv 1 2 3\n"), "m.obj:2: unknown keyword 'vv'");
}

// -2^63, whose negation overflows int64 (UBSan caught the reader doing
// that), and its neighbour are refused like any index before the first.
TEST(IoObj, MostNegativeIndicesAreRefusedWithoutOverflow) {
  const auto obj = [](const std::string& text) { return error_of(MeshFormat::kObj, text, "m.obj"); };
  EXPECT_EQ(obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9223372036854775808\n"),
            "m.obj:4: face corner '-9223372036854775808': vertex index -9223372036854775808 reaches before the "
            "first of 3 so far");
  EXPECT_EQ(obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9223372036854775807\n"),
            "m.obj:4: face corner '-9223372036854775807': vertex index -9223372036854775807 reaches before the "
            "first of 3 so far");
  EXPECT_EQ(obj("v 0 0 0\nvt 0 0\nf 1/-9223372036854775808 1/1 1/1\n"),
            "m.obj:3: face corner '1/-9223372036854775808': texture index -9223372036854775808 reaches before the "
            "first of 1 so far");
  EXPECT_EQ(obj("v 0 0 0\nvn 0 0 1\nf 1//-9223372036854775808 1//1 1//1\n"),
            "m.obj:3: face corner '1//-9223372036854775808': normal index -9223372036854775808 reaches before the "
            "first of 1 so far");
  // One past the int64 range is not an integer at all.
  EXPECT_EQ(obj("v 0 0 0\nf 1 1 -9223372036854775809\n"),
            "m.obj:2: face corner '-9223372036854775809': vertex index '-9223372036854775809' is not a non-zero "
            "integer");
}

// ---------------------------------------------------------------- OFF

TEST(IoOff, ReadsCommentsPolygonsColoursAndCountsOnTheHeaderLine) {
  const std::string text =
      "OFF # a square and a triangle\n"
      "\n# counts\n4 2 5\n"
      "0 0 0\n1 0 0   # x y z\n1 1 0\n0 1 0\n"
      "4 0 1 2 3 255 0 0\n"  // a colour after the indices
      "3 0 1 3\n\n";
  const Mesh m = parse_off(test::as_bytes(text), "m.off");
  EXPECT_EQ(m.vertex_count(), 4u);
  const std::vector<std::array<std::uint32_t, 3>> expected = {{0, 1, 2}, {0, 2, 3}, {0, 1, 3}};
  EXPECT_EQ(m.triangles, expected);
  const Mesh same = parse_off(test::as_bytes("OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"), "m.off");
  EXPECT_EQ(same.face_count(), 1u);
  const Mesh coloured =
      parse_off(test::as_bytes("COFF\n3 1 0\n0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n0 1 0 1 1 1 1\n3 0 1 2\n"), "m.off");
  EXPECT_EQ(coloured.positions[1], (Vec3f{1, 0, 0}));
}

TEST(IoOff, ErrorsNameTheFileLineAndWhat) {
  const auto off = [](const std::string& text) { return error_of(MeshFormat::kOff, text, "m.off"); };
  EXPECT_EQ(off(""), "m.off: empty file (no OFF header)");
  EXPECT_EQ(off("PLY\n"), "m.off:1: not an OFF file (first word 'PLY', expected OFF)");
  EXPECT_EQ(off("OFF BINARY\n"), "m.off:1: binary OFF is not supported");
  EXPECT_EQ(off("OFF\n3\n"), "m.off:2: counts line needs the numbers of vertices and faces (and edges)");
  EXPECT_EQ(off("OFF\n3 -1 0\n"), "m.off:2: count '-1' is not a non-negative integer");
  EXPECT_EQ(off("OFF\n1000 1 0\n0 0 0\n"), "m.off:2: 1000 vertices cannot fit in the 6 bytes that follow");
  EXPECT_EQ(off("OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n"), "m.off:4: vertex 1: 2 values, expected x y z");
  EXPECT_EQ(off("OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n"), "m.off:4: vertex 1: 'inf' is not finite");
  EXPECT_EQ(off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"), "m.off:6: face 0: vertex index 3 >= vertex count 3");
  EXPECT_EQ(off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n"),
            "m.off:6: face 0: vertex count '2' is not an integer >= 3");
  EXPECT_EQ(off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n"), "m.off:6: face 0: 3 indices, header of the face says 4");
  EXPECT_EQ(off("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n          \n"),
            "m.off:7: face 1: the file ends (header says 2 faces)");
  EXPECT_EQ(off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n"),
            "m.off:7: data after the last face: the header's counts are too small");
}

// ---------------------------------------------------------------- STL

std::string binary_stl(const std::string& header80, const std::vector<std::array<float, 12>>& facets) {
  test::Bytes b;
  std::string h = header80;
  h.resize(80, ' ');
  b.text(h).little(static_cast<std::uint32_t>(facets.size()));
  for (const auto& f : facets) {
    for (float v : f) b.little(v);
    b.little(std::uint16_t{0});
  }
  return b.data;
}

TEST(IoStl, BinaryFileBeginningWithSolidIsReadAsBinary) {
  const std::string bytes =
      binary_stl("solid but binary", {{0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1}});
  const Mesh m = parse_stl(test::as_bytes(bytes), "b.stl");
  EXPECT_EQ(m.vertex_count(), 4u);  // (0,0,0) and (0,1,0) shared
  const std::vector<std::array<std::uint32_t, 3>> expected = {{0, 1, 2}, {0, 2, 3}};
  EXPECT_EQ(m.triangles, expected);
}

TEST(IoStl, WeldsMinusZeroWithZero) {
  const std::string bytes =
      binary_stl("", {{0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, -0.0f, -0.0f, 0, 0, 1, 0, 0, 0, 1}});
  EXPECT_EQ(parse_stl(test::as_bytes(bytes), "b.stl").vertex_count(), 4u);
}

TEST(IoStl, ReadsAsciiWithSeveralSolids) {
  const std::string text =
      "solid one\r\n  facet normal 0 0 1\r\n    outer loop\r\n      vertex 0 0 0\r\n      vertex 1 0 0\r\n"
      "      vertex 0 1 0\r\n    endloop\r\n  endfacet\r\nendsolid one\r\n"
      "solid two\nfacet normal 0 0 1 outer loop vertex 0 0 0 vertex 0 1 0 vertex -1 0 0 endloop endfacet\n"
      "endsolid two\n";
  const Mesh m = parse_stl(test::as_bytes(text), "a.stl");
  EXPECT_EQ(m.vertex_count(), 4u);
  EXPECT_EQ(m.face_count(), 2u);
}

TEST(IoStl, ErrorsNameTheFileAndThePlace) {
  const auto stl = [](const std::string& text) { return error_of(MeshFormat::kStl, text, "m.stl"); };
  EXPECT_EQ(stl("hello"),
            "m.stl: not an STL file: 5 bytes, shorter than a binary STL header (84) and not ascii ('solid')");
  std::string bytes = binary_stl("", {{0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0}});
  EXPECT_EQ(stl(bytes.substr(0, 120)),
            "m.stl: binary STL: header says 1 triangles (134 bytes), the file has 120 bytes");
  bytes = binary_stl("", {{0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0}});
  const float nan = std::numeric_limits<float>::quiet_NaN();
  bytes = binary_stl("", {{0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, 0, 0, 0, 1, 0, 0, 0, nan, 0}});
  EXPECT_EQ(stl(bytes), "m.stl: binary STL: triangle 1, vertex 2: coordinate not finite (byte offset 174)");
  const std::string head = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n";
  EXPECT_EQ(stl(head + "vertex 0 1 0\nendloop\nendfacet\n"), "m.stl:8: the file ends inside a solid (no endsolid)");
  EXPECT_EQ(stl(head + "vertex 0 x 0\n"), "m.stl:6: facet 0, vertex: 'x' is not a number");
  EXPECT_EQ(stl(head + "vertex 0 1 0\nvertex 1 1 0\nendloop\n"),
            "m.stl:7: facet 0: more than 3 vertices (STL facets are triangles)");
  EXPECT_EQ(stl(head + "vertex 0 1 0\nendloop\nendfacet\nfacet normal 0 0 1\nouter lop\n"),
            "m.stl:10: facet 1: expected 'loop', found 'lop'");
  EXPECT_EQ(stl("solid s\nface normal 0 0 1\n"), "m.stl:2: facet 0: expected 'facet', found 'face'");
}

}  // namespace
}  // namespace holefill::io
