// The generic PLY reader and writer: exact round trips in all three formats,
// files built byte by byte, line endings, the Stanford quirks, real data.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "io/io.h"
#include "io_test_util.h"

namespace holefill::io {
namespace {

using test::Bytes;

PlyProperty scalar(std::string name, PlyType type, std::vector<double> values) {
  PlyProperty p;
  p.name = std::move(name);
  p.type = type;
  p.values = std::move(values);
  return p;
}

PlyProperty list(std::string name, PlyType count_type, PlyType type, std::vector<std::vector<double>> items) {
  PlyProperty p;
  p.name = std::move(name);
  p.is_list = true;
  p.count_type = count_type;
  p.type = type;
  p.offsets.push_back(0);
  for (const auto& item : items) {
    p.values.append(item.begin(), item.end());
    p.offsets.push_back(p.values.size());
  }
  return p;
}

// Three items whose values sit at the extremes of every PLY type.
PlyData every_type_sample() {
  PlyData data;
  data.comments = {"made by holefill tests", ""};
  data.obj_info = {"num_cols 2", "num_rows 3"};
  PlyElement e;
  e.name = "sample";
  e.count = 3;
  e.properties = {
      scalar("i8", PlyType::kInt8, {-128, 127, 0}),
      scalar("u8", PlyType::kUInt8, {0, 255, 17}),
      scalar("i16", PlyType::kInt16, {-32768, 32767, -1}),
      scalar("u16", PlyType::kUInt16, {0, 65535, 1000}),
      scalar("i32", PlyType::kInt32, {-2147483648.0, 2147483647.0, 5}),
      scalar("u32", PlyType::kUInt32, {0, 4294967295.0, 40256}),
      scalar("f32", PlyType::kFloat32,
             {static_cast<double>(0.1f), static_cast<double>(std::numeric_limits<float>::max()),
              static_cast<double>(std::numeric_limits<float>::denorm_min())}),
      scalar("f64", PlyType::kFloat64, {0.1, -1e300, std::numeric_limits<double>::infinity()}),
      list("l_u8_i32", PlyType::kUInt8, PlyType::kInt32, {{}, {1, 2, 3}, {-7}}),
      list("l_i8_f32", PlyType::kInt8, PlyType::kFloat32, {{0.5, -0.25}, {}, {3}}),
      list("l_u16_f64", PlyType::kUInt16, PlyType::kFloat64, {{1.0 / 3.0}, {}, {}}),
      list("l_i16_u8", PlyType::kInt16, PlyType::kUInt8, {{255}, {0, 1}, {}}),
      list("l_i32_u16", PlyType::kInt32, PlyType::kUInt16, {{}, {65535}, {}}),
      list("l_u32_i16", PlyType::kUInt32, PlyType::kInt16, {{-32768, 32767}, {}, {}}),
  };
  data.elements.push_back(e);
  PlyElement empty;
  empty.name = "nothing";
  empty.count = 0;
  empty.properties = {scalar("v", PlyType::kFloat32, {})};
  data.elements.push_back(empty);
  return data;
}

void expect_same(const PlyData& a, const PlyData& b) {
  EXPECT_EQ(a.comments, b.comments);
  EXPECT_EQ(a.obj_info, b.obj_info);
  ASSERT_EQ(a.elements.size(), b.elements.size());
  for (std::size_t i = 0; i < a.elements.size(); ++i) {
    const PlyElement& ea = a.elements[i];
    const PlyElement& eb = b.elements[i];
    EXPECT_EQ(ea.name, eb.name);
    EXPECT_EQ(ea.count, eb.count);
    ASSERT_EQ(ea.properties.size(), eb.properties.size());
    for (std::size_t j = 0; j < ea.properties.size(); ++j) {
      const PlyProperty& pa = ea.properties[j];
      const PlyProperty& pb = eb.properties[j];
      EXPECT_EQ(pa.name, pb.name);
      EXPECT_EQ(pa.type, pb.type) << pa.name;
      EXPECT_EQ(pa.is_list, pb.is_list) << pa.name;
      if (pa.is_list) {
        EXPECT_EQ(pa.count_type, pb.count_type) << pa.name;
      }
      EXPECT_EQ(pa.values, pb.values) << pa.name;
      EXPECT_EQ(pa.offsets, pb.offsets) << pa.name;
    }
  }
}

class IoPlyRoundTrip : public ::testing::TestWithParam<PlyFormat> {};

TEST_P(IoPlyRoundTrip, KeepsEveryTypeExactly) {
  const auto path = test::scratch_dir() / "sample.ply";
  const PlyData original = every_type_sample();
  write_ply(original, path, GetParam());
  const PlyData read = read_ply(path);
  EXPECT_EQ(read.format, GetParam());
  expect_same(original, read);
}

INSTANTIATE_TEST_SUITE_P(Io, IoPlyRoundTrip,
                         ::testing::Values(PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian,
                                           PlyFormat::kBinaryBigEndian),
                         [](const auto& info) {
                           switch (info.param) {
                             case PlyFormat::kAscii: return std::string("Ascii");
                             case PlyFormat::kBinaryLittleEndian: return std::string("BinaryLittleEndian");
                             case PlyFormat::kBinaryBigEndian: return std::string("BinaryBigEndian");
                           }
                           return std::string("Unknown");
                         });

TEST(IoPlyRead, ParsesBigEndianFileBuiltByteByByte) {
  Bytes bytes;
  bytes.text(
      "ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty float x\nproperty double y\n"
      "property short z\nproperty uint w\nelement face 1\nproperty list uchar int vertex_indices\n"
      "end_header\n");
  bytes.big(1.5f).big(-2.25).big(std::int16_t{-300}).big(std::uint32_t{4000000000u});
  bytes.big(-0.5f).big(1e-10).big(std::int16_t{7}).big(std::uint32_t{1});
  bytes.big(std::uint8_t{3}).big(std::int32_t{0}).big(std::int32_t{1}).big(std::int32_t{-1});
  const PlyData data = parse_ply(test::as_bytes(bytes.data), "be.ply");
  EXPECT_EQ(data.format, PlyFormat::kBinaryBigEndian);
  const PlyElement* vertex = data.find("vertex");
  ASSERT_NE(vertex, nullptr);
  EXPECT_EQ(vertex->find("x")->values, (std::vector<double>{1.5, -0.5}));
  EXPECT_EQ(vertex->find("y")->values, (std::vector<double>{-2.25, 1e-10}));
  EXPECT_EQ(vertex->find("z")->values, (std::vector<double>{-300, 7}));
  EXPECT_EQ(vertex->find("w")->values, (std::vector<double>{4000000000.0, 1}));
  const PlyProperty* indices = data.find("face")->find("vertex_indices");
  EXPECT_EQ(indices->values, (std::vector<double>{0, 1, -1}));
  EXPECT_EQ(indices->offsets, (std::vector<std::uint64_t>{0, 3}));
}

TEST(IoPlyRead, ParsesLittleEndianFileBuiltByteByByte) {
  Bytes bytes;
  bytes.text(
      "ply\nformat binary_little_endian 1.0\nelement v 2\nproperty int8 a\nproperty uint16 b\n"
      "property list uint16 float64 l\nend_header\n");
  bytes.little(std::int8_t{-5}).little(std::uint16_t{513}).little(std::uint16_t{1}).little(0.125);
  bytes.little(std::int8_t{5}).little(std::uint16_t{2}).little(std::uint16_t{0});
  const PlyData data = parse_ply(test::as_bytes(bytes.data), "le.ply");
  const PlyElement* v = data.find("v");
  EXPECT_EQ(v->find("a")->values, (std::vector<double>{-5, 5}));
  EXPECT_EQ(v->find("b")->values, (std::vector<double>{513, 2}));
  EXPECT_EQ(v->find("l")->values, (std::vector<double>{0.125}));
  EXPECT_EQ(v->find("l")->offsets, (std::vector<std::uint64_t>{0, 1, 1}));
  EXPECT_EQ(v->find("l")->count_type, PlyType::kUInt16);
}

TEST(IoPlyRead, AcceptsClassicAndSizedTypeNames) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement e 1\n"
      "property char a\nproperty int8 b\nproperty uchar c\nproperty uint8 d\n"
      "property short e\nproperty int16 f\nproperty ushort g\nproperty uint16 h\n"
      "property int i\nproperty int32 j\nproperty uint k\nproperty uint32 l\n"
      "property float m\nproperty float32 n\nproperty double o\nproperty float64 p\n"
      "end_header\n-1 -2 3 4 -5 -6 7 8 -9 -10 11 12 0.5 1.5 2.5 3.5\n";
  const PlyData data = parse_ply(test::as_bytes(text), "types.ply");
  const auto& props = data.elements[0].properties;
  const std::vector<PlyType> expected = {PlyType::kInt8,    PlyType::kInt8,    PlyType::kUInt8,   PlyType::kUInt8,
                                         PlyType::kInt16,   PlyType::kInt16,   PlyType::kUInt16,  PlyType::kUInt16,
                                         PlyType::kInt32,   PlyType::kInt32,   PlyType::kUInt32,  PlyType::kUInt32,
                                         PlyType::kFloat32, PlyType::kFloat32, PlyType::kFloat64, PlyType::kFloat64};
  ASSERT_EQ(props.size(), expected.size());
  for (std::size_t i = 0; i < props.size(); ++i) EXPECT_EQ(props[i].type, expected[i]) << props[i].name;
  EXPECT_EQ(props[12].values, std::vector<double>{0.5});
  EXPECT_EQ(props[0].values, std::vector<double>{-1});
}

TEST(IoPlyRead, AsciiFloatIsStoredAsTheFloat32ABinaryFileWouldHold) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement v 1\nproperty float x\nproperty double y\nend_header\n0.1 0.1\n";
  const PlyData data = parse_ply(test::as_bytes(text), "f.ply");
  EXPECT_EQ(data.elements[0].properties[0].values[0], static_cast<double>(0.1f));
  EXPECT_EQ(data.elements[0].properties[1].values[0], 0.1);
}

TEST(IoPlyRead, AcceptsCrlfInHeaderAndAsciiBody) {
  const std::string text =
      "ply\r\nformat ascii 1.0\r\ncomment windows\r\nelement vertex 2\r\nproperty float x\r\n"
      "property float y\r\nelement face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n"
      "1 2 \r\n3 4\r\n3 0 1 0\r\n";
  const PlyData data = parse_ply(test::as_bytes(text), "crlf.ply");
  EXPECT_EQ(data.comments, std::vector<std::string>{"windows"});
  EXPECT_EQ(data.find("vertex")->find("y")->values, (std::vector<double>{2, 4}));
  EXPECT_EQ(data.find("face")->find("vertex_indices")->values, (std::vector<double>{0, 1, 0}));
}

TEST(IoPlyRead, CrlfHeaderBeforeBinaryBodyStartingWithLineFeedByte) {
  Bytes bytes;
  bytes.text("ply\r\nformat binary_little_endian 1.0\r\nelement v 2\r\nproperty uchar a\r\nend_header\r\n");
  bytes.little(std::uint8_t{'\n'}).little(std::uint8_t{'\r'});
  const PlyData data = parse_ply(test::as_bytes(bytes.data), "crlf_bin.ply");
  EXPECT_EQ(data.elements[0].properties[0].values, (std::vector<double>{10, 13}));
}

TEST(IoPlyRead, IgnoresStrayWordsBeforeTheFirstElement) {
  const std::string text =
      "ply\nformat ascii 1.0\nobj_info num_cols 2\nbye\nbye\n\nelement vertex 1\nproperty float x\nend_header\n5\n";
  const PlyData data = parse_ply(test::as_bytes(text), "bye.ply");
  EXPECT_EQ(data.find("vertex")->find("x")->values, std::vector<double>{5});
  EXPECT_EQ(data.obj_info_value("num_cols"), "2");
}

TEST(IoPlyRead, KeepsCommentsObjInfoAndExtraElements) {
  const std::string text =
      "ply\nformat ascii 1.0\ncomment first comment\nobj_info is_mesh 0\ncomment second\n"
      "obj_info echo_lgincr 0.000500\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nelement camera 1\nproperty float view_px\nend_header\n1 2 3 200\n9.5\n";
  const PlyData data = parse_ply(test::as_bytes(text), "extra.ply");
  EXPECT_EQ(data.comments, (std::vector<std::string>{"first comment", "second"}));
  EXPECT_EQ(data.obj_info, (std::vector<std::string>{"is_mesh 0", "echo_lgincr 0.000500"}));
  EXPECT_EQ(data.obj_info_value("echo_lgincr"), "0.000500");
  EXPECT_EQ(data.obj_info_value("absent"), std::nullopt);
  EXPECT_EQ(data.find("vertex")->find("red")->values, std::vector<double>{200});
  EXPECT_EQ(data.find("camera")->find("view_px")->values, std::vector<double>{9.5});
}

TEST(IoPlyRead, ReadsStanfordRangeScanBun000) {
  const PlyData data = read_ply(HOLEFILL_DATA_DIR "/bunny/scans/bun000.ply");
  EXPECT_EQ(data.format, PlyFormat::kAscii);
  ASSERT_NE(data.find("vertex"), nullptr);
  ASSERT_NE(data.find("range_grid"), nullptr);
  EXPECT_EQ(data.find("vertex")->count, 40256u);
  EXPECT_EQ(data.find("vertex")->find("z")->values.size(), 40256u);
  const PlyElement& grid = *data.find("range_grid");
  EXPECT_EQ(grid.count, 204800u);
  const PlyProperty* cells = grid.find("vertex_indices");
  ASSERT_NE(cells, nullptr);
  EXPECT_EQ(cells->count_type, PlyType::kUInt8);
  EXPECT_EQ(cells->type, PlyType::kInt32);
  EXPECT_EQ(cells->offsets.size(), 204801u);
  EXPECT_EQ(cells->values.size(), 40256u);  // every vertex sits in exactly one cell
  EXPECT_EQ(data.obj_info_value("num_cols"), "512");
  EXPECT_EQ(data.obj_info_value("num_rows"), "400");
}

TEST(IoPlyRead, ReadsStanfordDragonScanWithByeLines) {
  const std::filesystem::path path = HOLEFILL_SHARED_DATA_DIR "/stanford/dragon_stand/dragonStandRight_0.ply";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared data not present: " << path;
  const PlyData data = read_ply(path);
  EXPECT_EQ(data.find("vertex")->count, 41841u);
  EXPECT_EQ(data.find("range_grid")->count, 126546u);
  EXPECT_EQ(data.obj_info_value("num_cols"), "483");
  EXPECT_EQ(data.obj_info_value("num_rows"), "262");
}

TEST(IoPlyRead, ReadsZipperedBunnyWithExtraVertexProperties) {
  const PlyData data = read_ply(HOLEFILL_DATA_DIR "/bunny/reconstruction/bun_zipper.ply");
  EXPECT_EQ(data.comments, std::vector<std::string>{"zipper output"});
  const PlyElement& vertex = *data.find("vertex");
  EXPECT_EQ(vertex.count, 35947u);
  ASSERT_NE(vertex.find("confidence"), nullptr);
  ASSERT_NE(vertex.find("intensity"), nullptr);
  EXPECT_EQ(vertex.find("x")->values[0], static_cast<double>(-0.0378297f));
  EXPECT_EQ(data.find("face")->count, 69451u);
}

TEST(IoPlyRead, ParsesEveryFuzzSeedAsAMesh) {
  // The committed seeds must be valid, or the fuzzer starts from rejects.
  const std::filesystem::path dir = HOLEFILL_DATA_DIR "/../fuzz/seeds/fuzz_ply";
  std::size_t seeds = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const Mesh mesh = read_mesh(entry.path());
    EXPECT_GE(mesh.vertex_count(), 3u) << entry.path();
    ++seeds;
  }
  EXPECT_GE(seeds, 5u);
}

// Each property is held at the size its file declares, not as double:
// float x, y, z at 4 bytes a value, the faces' int indices at 4, uchar
// properties at 1; the values read back exactly. A binary file's lists are
// reserved exactly (an ascii file's grow by doubling).
TEST(IoPlyRead, HoldsEachPropertyAtItsDeclaredSize) {
  const auto path = test::scratch_dir() / "bunny.ply";
  const PlyData ascii = read_ply(HOLEFILL_DATA_DIR "/bunny/reconstruction/bun_zipper.ply");
  write_ply(ascii, path, PlyFormat::kBinaryLittleEndian);
  const PlyData data = read_ply(path);
  const PlyElement& vertex = *data.find("vertex");
  for (const char* axis : {"x", "y", "z"}) {
    const PlyValues& v = vertex.find(axis)->values;
    EXPECT_EQ(v.storage_type(), PlyType::kFloat32) << axis;
    EXPECT_EQ(v.memory_bytes(), 4 * vertex.count) << axis;
  }
  EXPECT_EQ(vertex.find("x")->values[0], static_cast<double>(-0.0378297f));
  const PlyProperty& faces = *data.find("face")->find("vertex_indices");
  EXPECT_EQ(faces.values.storage_type(), PlyType::kInt32);
  EXPECT_EQ(faces.values.memory_bytes(), 4 * 3 * data.find("face")->count);
  const PlyData every = parse_ply(test::as_bytes("ply\nformat ascii 1.0\nelement e 2\nproperty uchar a\n"
                                                 "property list uchar short b\nend_header\n7 2 -3 4\n255 0\n"),
                                  "e.ply");
  const PlyElement& e = every.elements[0];
  EXPECT_EQ(e.properties[0].values.storage_type(), PlyType::kUInt8);
  EXPECT_EQ(e.properties[0].values, (std::vector<double>{7, 255}));
  EXPECT_EQ(e.properties[1].values.storage_type(), PlyType::kInt16);
  EXPECT_EQ(e.properties[1].values, (std::vector<double>{-3, 4}));
}

TEST(IoPlyValues, HandMadeValuesAreHeldAsDoubleAndCompareByValue) {
  PlyValues v = {1.5, -2};
  EXPECT_EQ(v.storage_type(), PlyType::kFloat64);
  v.push_back(3);
  v.set(0, 0.25);
  EXPECT_EQ(v, (std::vector<double>{0.25, -2, 3}));
  PlyValues f = PlyValues::of_type(PlyType::kFloat32);
  f.push_back(0.25);
  f.push_back(-2);
  f.push_back(3);
  EXPECT_EQ(f, v);
  EXPECT_EQ(f.memory_bytes(), 4 * f.as_vector<float>()->capacity());
  EXPECT_EQ(v.to_vector(), (std::vector<double>{0.25, -2, 3}));
}

}  // namespace
}  // namespace holefill::io
