// One test per class of bad PLY input: each must throw InputError whose
// message names the file and the place (header line, element, item,
// property, body line or byte offset).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "io/io.h"
#include "io_test_util.h"

namespace holefill::io {
namespace {

using test::Bytes;
using test::expect_input_error;

void expect_parse_error(const std::string& bytes, std::initializer_list<std::string_view> parts) {
  expect_input_error([&] { parse_ply(test::as_bytes(bytes), "bad.ply"); }, parts);
}

void expect_mesh_error(const std::string& bytes, std::initializer_list<std::string_view> parts) {
  expect_input_error([&] { mesh_from_ply(parse_ply(test::as_bytes(bytes), "bad.ply"), "bad.ply"); }, parts);
}

const std::string kAsciiVertexHeader =
    "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n";
const std::string kBinaryVertexHeader =
    "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
    "property float z\n";

TEST(IoPlyErrors, EmptyFile) { expect_parse_error("", {"bad.ply: empty file"}); }

TEST(IoPlyErrors, MissingPlyMagic) {
  expect_parse_error("plx\nformat ascii 1.0\nend_header\n", {"bad.ply:", "not a PLY file"});
}

TEST(IoPlyErrors, HeaderWithoutEndHeader) {
  expect_parse_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n",
                     {"bad.ply:", "header line 4", "no end_header"});
}

TEST(IoPlyErrors, UnknownFormat) {
  expect_parse_error("ply\nformat binary_middle_endian 1.0\nend_header\n",
                     {"bad.ply: header line 2", "unknown format 'binary_middle_endian'"});
}

TEST(IoPlyErrors, FormatLineWithoutVersion) {
  expect_parse_error("ply\nformat ascii\nend_header\n", {"bad.ply: header line 2", "format"});
}

TEST(IoPlyErrors, UnsupportedVersion) {
  expect_parse_error("ply\nformat ascii 2.0\nend_header\n", {"bad.ply: header line 2", "version '2.0'"});
}

TEST(IoPlyErrors, UnknownPropertyType) {
  expect_parse_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\nend_header\n1\n",
                     {"bad.ply: header line 4: unknown property type 'flot'"});
}

TEST(IoPlyErrors, FloatListCountType) {
  expect_parse_error("ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n",
                     {"bad.ply: header line 4", "not an integer type"});
}

TEST(IoPlyErrors, UnknownLineAfterAnElementIsNotSkipped) {
  expect_parse_error(kAsciiVertexHeader + "proprety float w\nend_header\n1 2 3\n4 5 6\n",
                     {"bad.ply: header line 7", "unknown keyword 'proprety'"});
}

TEST(IoPlyErrors, MultiWordUnknownLineBeforeElementsIsNotSkipped) {
  expect_parse_error("ply\nformat ascii 1.0\nelemnt vertex 1\nelement vertex 1\nproperty float x\nend_header\n1\n",
                     {"bad.ply: header line 3", "unknown keyword 'elemnt'"});
}

TEST(IoPlyErrors, PropertyBeforeAnyElement) {
  expect_parse_error("ply\nformat ascii 1.0\nproperty float x\nend_header\n",
                     {"bad.ply: header line 3", "property before any element"});
}

TEST(IoPlyErrors, ElementCountNotANumber) {
  expect_parse_error("ply\nformat ascii 1.0\nelement vertex -3\nproperty float x\nend_header\n",
                     {"bad.ply: header line 3", "element vertex: bad count '-3'"});
}

TEST(IoPlyErrors, ElementWithItemsButNoProperties) {
  expect_parse_error("ply\nformat binary_little_endian 1.0\nelement nothing 1000000000000\nend_header\n",
                     {"bad.ply: header line 3", "element nothing", "no properties"});
}

TEST(IoPlyErrors, HeaderCountBiggerThanTheFileCanHold) {
  // 10^15 vertices of 12 bytes: must fail before allocating anything.
  expect_parse_error(
      "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000000\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n0123456789ab",
      {"bad.ply: header line 3", "element vertex: count 1000000000000000 cannot fit", "12 bytes"});
}

TEST(IoPlyErrors, AsciiHeaderCountBiggerThanTheFileCanHold) {
  expect_parse_error("ply\nformat ascii 1.0\nelement vertex 9000000000000000000\nproperty float x\nend_header\n1\n",
                     {"bad.ply: header line 3", "element vertex", "cannot fit"});
}

TEST(IoPlyErrors, TruncatedBinaryData) {
  Bytes b;
  b.text(kBinaryVertexHeader + "end_header\n").little(1.0f).little(2.0f).little(3.0f).little(4.0f);
  // The size check passes for a body of 16 bytes < 24 only if counted per
  // item, so cut the file inside a list instead.
  Bytes lists;
  lists
      .text(
          "ply\nformat binary_little_endian 1.0\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n")
      .little(std::uint8_t{3})
      .little(0)
      .little(1)
      .little(2)
      .little(std::uint8_t{3})
      .little(0);
  expect_parse_error(lists.data,
                     {"bad.ply: element face 1, property vertex_indices: truncated data", "binary, byte offset"});
  expect_parse_error(b.data, {"bad.ply:", "element vertex", "cannot fit"});
}

TEST(IoPlyErrors, TruncatedAsciiData) {
  // Long enough for the header's size check, short of the second vertex.
  expect_parse_error(kAsciiVertexHeader + "end_header\n1.0 2.0 3.0\n",
                     {"bad.ply: element vertex 1: truncated data (ascii, line 9)"});
}

TEST(IoPlyErrors, AsciiLineWithTooFewValues) {
  expect_parse_error(kAsciiVertexHeader + "end_header\n1 2 3\n4.0 5.0\n",
                     {"bad.ply: element vertex 1, property z (line 9): missing value"});
}

TEST(IoPlyErrors, AsciiLineWithTooManyValues) {
  expect_parse_error(kAsciiVertexHeader + "end_header\n1 2 3 4\n5 6 7\n",
                     {"bad.ply: element vertex 0 (line 8): more values"});
}

TEST(IoPlyErrors, BinaryTrailingDataAfterLastElement) {
  Bytes b;
  b.text(kBinaryVertexHeader + "end_header\n");
  for (int i = 0; i < 7; ++i) b.little(static_cast<float>(i));
  expect_parse_error(b.data, {"bad.ply: 4 bytes after the last element", "byte offset"});
}

TEST(IoPlyErrors, AsciiTrailingDataAfterLastElement) {
  expect_parse_error(kAsciiVertexHeader + "end_header\n1 2 3\n4 5 6\n7 8 9\n",
                     {"bad.ply: line 10: data after the last element"});
}

TEST(IoPlyErrors, NonNumericAsciiToken) {
  expect_parse_error(kAsciiVertexHeader + "end_header\n1 2 3\n4 abc 6\n",
                     {"bad.ply: element vertex 1, property y (line 9): 'abc' is not a number"});
}

TEST(IoPlyErrors, NonIntegerAsciiTokenForIntegerType) {
  expect_parse_error("ply\nformat ascii 1.0\nelement v 1\nproperty int i\nend_header\n2.5\n",
                     {"bad.ply: element v 0, property i (line 6): '2.5' is not an integer"});
}

TEST(IoPlyErrors, AsciiIntegerOutOfRangeForItsType) {
  expect_parse_error("ply\nformat ascii 1.0\nelement v 1\nproperty uchar c\nend_header\n300\n",
                     {"bad.ply: element v 0, property c (line 6): 300 out of range for uchar"});
}

TEST(IoPlyErrors, GarbageBytes) {
  std::string garbage = "ply\n";
  for (int i = 0; i < 200; ++i) garbage.push_back(static_cast<char>((i * 97 + 13) % 256));
  expect_parse_error(garbage, {"bad.ply: header line"});
}

TEST(IoPlyErrors, NegativeBinaryListCount) {
  Bytes b;
  b.text("ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list char int vertex_indices\nend_header\n")
      .big(std::int8_t{-1})
      .big(0);
  expect_parse_error(b.data, {"bad.ply: element face 0, property vertex_indices: negative list count -1"});
}

TEST(IoPlyErrors, NegativeAsciiListCount) {
  expect_parse_error(
      "ply\nformat ascii 1.0\nelement face 1\nproperty list int int vertex_indices\nend_header\n-2 0 1\n",
      {"bad.ply: element face 0, property vertex_indices (line 6): negative list count -2"});
}

TEST(IoPlyErrors, HugeBinaryListCount) {
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uint int vertex_indices\nend_header\n";
  Bytes b;
  b.text(header).little(std::uint32_t{4000000000u}).little(1).little(2);
  const std::string offset = "(binary, byte offset " + std::to_string(header.size() + 4) + ")";
  expect_parse_error(b.data, {"bad.ply: element face 0, property vertex_indices: truncated data", offset});
}

TEST(IoPlyErrors, HugeAsciiListCount) {
  expect_parse_error(
      "ply\nformat ascii 1.0\nelement face 1\nproperty list uint int vertex_indices\nend_header\n"
      "4000000000 1 2\n",
      {"bad.ply: element face 0, property vertex_indices (line 6): missing value"});
}

TEST(IoPlyErrors, VertexIndexOutOfRange) {
  expect_mesh_error(kAsciiVertexHeader +
                        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                        "0 0 0\n1 1 1\n3 0 1 5\n",
                    {"bad.ply: element face 0: vertex index 5 >= vertex count 2"});
}

TEST(IoPlyErrors, NegativeVertexIndex) {
  expect_mesh_error(kAsciiVertexHeader +
                        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                        "0 0 0\n1 1 1\n3 0 1 -1\n",
                    {"bad.ply: element face 0: vertex index -1 is not a non-negative integer"});
}

TEST(IoPlyErrors, FaceWithTwoVertices) {
  expect_mesh_error(kAsciiVertexHeader +
                        "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
                        "0 0 0\n1 1 1\n3 0 1 1\n2 0 1\n",
                    {"bad.ply: element face 1: 2 vertices, a face needs at least 3"});
}

TEST(IoPlyErrors, NanCoordinateInBinary) {
  Bytes b;
  b.text(kBinaryVertexHeader + "end_header\n").little(0.0f).little(0.0f).little(0.0f);
  b.little(1.0f).little(std::numeric_limits<float>::quiet_NaN()).little(1.0f);
  expect_mesh_error(b.data, {"bad.ply: element vertex 1, property y: not finite"});
}

TEST(IoPlyErrors, InfiniteCoordinateInAscii) {
  expect_mesh_error(kAsciiVertexHeader + "end_header\n0 0 -inf\n1 1 1\n",
                    {"bad.ply: element vertex 0, property z: not finite"});
}

TEST(IoPlyErrors, MeshWithoutVertexElement) {
  expect_mesh_error("ply\nformat ascii 1.0\nelement point 1\nproperty float x\nend_header\n1\n",
                    {"bad.ply: no element vertex"});
}

TEST(IoPlyErrors, MeshFaceWithoutIndexList) {
  expect_mesh_error(kAsciiVertexHeader + "element face 1\nproperty int corners\nend_header\n0 0 0\n1 1 1\n3\n",
                    {"bad.ply: element face", "vertex_indices"});
}

TEST(IoPlyErrors, MissingFileIsIoErrorNamingIt) {
  const auto path = test::scratch_dir() / "absent.ply";
  try {
    read_ply(path);
    ADD_FAILURE() << "no IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.ply"), std::string::npos) << e.what();
  }
}

TEST(IoPlyErrors, ReadMeshNamesThePathGiven) {
  const auto path = test::scratch_dir() / "named.ply";
  {
    std::ofstream out(path, std::ios::binary);
    out << kAsciiVertexHeader << "end_header\n0 0 0\n1 x 1\n";
  }
  expect_input_error([&] { read_mesh(path); }, {"named.ply: element vertex 1, property y (line 9)"});
}

}  // namespace
}  // namespace holefill::io
