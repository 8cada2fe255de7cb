#pragma once
// holefill::io: PLY (ascii, binary little and big endian), and meshes in
// and out as PLY, OBJ, OFF and STL (ascii and binary).
//
// Two levels: a generic PLY reader/writer that keeps every element and
// property (the range scans of holefill::scan use `range_grid` lists and
// `obj_info` lines), and mesh-level readers and writers, chosen by the
// file's extension: read_mesh / write_mesh.
//
// Every reader validates everything it reads and throws InputError whose
// message names the file and the place at fault, e.g.
//   "bun000.ply: header line 12: unknown property type 'flot'"
//   "bun000.ply: element face 17: vertex index 99999 >= vertex count 40256"
//   "bun000.ply: element vertex 3, property y: not finite"
//   "bun000.ply: element vertex 120: truncated data (binary, byte offset 2891)"
// It never crashes, hangs or allocates without bound on hostile input (the
// counts of a header are checked against the size of the file before any
// allocation). Writers go through write_file_atomically: no partial output.
#include <array>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "core/core.h"

namespace holefill::io {

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

enum class PlyType { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64 };

// The values of one property, held at a size of their own: the reader keeps
// each property at the type its file declares (a float costs 4 bytes, an int
// 4, a uchar 1), values built by hand are held as double. They read as
// double, which is exact for every PLY type, whatever they are held as.
class PlyValues {
 public:
  PlyValues() = default;                                               // empty, held as double
  PlyValues(std::vector<double> values) : data_(std::move(values)) {}  // NOLINT: implicit on purpose
  PlyValues(std::initializer_list<double> values) : data_(std::vector<double>(values)) {}
  // No values, held as `type`.
  static PlyValues of_type(PlyType type);

  // The type the values are held as.
  PlyType storage_type() const { return static_cast<PlyType>(kStorageTypes[data_.index()]); }
  std::size_t size() const {
    return std::visit([](const auto& v) { return v.size(); }, data_);
  }
  bool empty() const { return size() == 0; }
  double operator[](std::size_t i) const {
    return std::visit([i](const auto& v) { return static_cast<double>(v[i]); }, data_);
  }
  // set and push_back convert `value` to the storage type, which it must
  // fit (the reader only stores values of the declared type; values held as
  // double take any double).
  void set(std::size_t i, double value) {
    std::visit([&](auto& v) { v[i] = static_cast<typename std::decay_t<decltype(v)>::value_type>(value); }, data_);
  }
  void push_back(double value) {
    std::visit([&](auto& v) { v.push_back(static_cast<typename std::decay_t<decltype(v)>::value_type>(value)); },
               data_);
  }
  void reserve(std::size_t n) {
    std::visit([n](auto& v) { v.reserve(n); }, data_);
  }
  void resize(std::size_t n) {
    std::visit([n](auto& v) { v.resize(n); }, data_);
  }
  // Replaces the values with [first, last), held as double.
  template <typename It>
  void assign(It first, It last) {
    data_ = std::vector<double>(first, last);
  }
  // Appends [first, last), each converted as by push_back.
  template <typename It>
  void append(It first, It last) {
    for (; first != last; ++first) push_back(static_cast<double>(*first));
  }
  // The vector holding the values if they are held as T, else nullptr.
  template <typename T>
  const std::vector<T>* as_vector() const {
    return std::get_if<std::vector<T>>(&data_);
  }
  template <typename T>
  std::vector<T>* as_vector() {
    return std::get_if<std::vector<T>>(&data_);
  }
  // Bytes held by the values.
  std::size_t memory_bytes() const {
    return std::visit([](const auto& v) { return v.capacity() * sizeof(v[0]); }, data_);
  }
  std::vector<double> to_vector() const {
    std::vector<double> out(size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = (*this)[i];
    return out;
  }

  // Equal values, whatever they are held as.
  friend bool operator==(const PlyValues& a, const PlyValues& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (a[i] != b[i]) return false;
    return true;
  }
  friend bool operator==(const PlyValues& a, const std::vector<double>& b) { return a == PlyValues(b); }

 private:
  // Alternative i of data_ holds PlyType kStorageTypes[i]; double comes
  // first so that a default PlyValues holds doubles.
  static constexpr std::array<int, 8> kStorageTypes = {
      static_cast<int>(PlyType::kFloat64), static_cast<int>(PlyType::kInt8),   static_cast<int>(PlyType::kUInt8),
      static_cast<int>(PlyType::kInt16),   static_cast<int>(PlyType::kUInt16), static_cast<int>(PlyType::kInt32),
      static_cast<int>(PlyType::kUInt32),  static_cast<int>(PlyType::kFloat32)};
  std::variant<std::vector<double>, std::vector<std::int8_t>, std::vector<std::uint8_t>, std::vector<std::int16_t>,
               std::vector<std::uint16_t>, std::vector<std::int32_t>, std::vector<std::uint32_t>, std::vector<float>>
      data_;
};

// One property of an element. Scalar properties hold `count` values in
// `values`; list properties hold, for item i, the values
// values[offsets[i] .. offsets[i+1]) (offsets has count + 1 entries).
// `type` (and `count_type` for lists) say what the file used; the reader
// holds the values as `type` (see PlyValues).
struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUInt8;  // lists only
  PlyValues values;
  std::vector<std::uint64_t> offsets;  // lists only
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;

  // The property called `name`, or nullptr.
  const PlyProperty* find(std::string_view name) const;
  PlyProperty* find(std::string_view name);
};

struct PlyData {
  PlyFormat format = PlyFormat::kBinaryLittleEndian;
  std::vector<std::string> comments;  // text after "comment "
  std::vector<std::string> obj_info;  // text after "obj_info "
  std::vector<PlyElement> elements;   // in file order

  // The element called `name`, or nullptr.
  const PlyElement* find(std::string_view name) const;
  PlyElement* find(std::string_view name);
  // The value of an "obj_info KEY VALUE" line, if present.
  std::optional<std::string> obj_info_value(std::string_view key) const;
};

// Parses a PLY file held in memory. `name` is used in error messages only.
// Accepts LF and CRLF line endings in the header (and in ascii bodies) and
// tolerates lines it can safely ignore between header keywords (e.g. the
// stray "bye" lines of some Stanford scans), but rejects anything that
// would change the meaning of the data.
//
// The rules, precisely:
// - Header: the first line is "ply"; one "format" line (version 1.0)
//   before the first element; blank lines are ignored anywhere. An unknown
//   line is ignored only if it lies before the first "element" line and is
//   a single word (like "bye"): it cannot be a misspelt element or property
//   declaration. Any other unknown line is an error. Element names are
//   unique, and property names unique within their element. An element with
//   items needs at least one property. List count types must be integers.
// - Sizes: before anything is allocated, every element count is checked
//   against the bytes after the header (binary: scalars plus list counts per
//   item; ascii: at least two characters per value); a list count is checked
//   against the bytes left before its values are read.
// - Ascii bodies hold one item per line (blank lines allowed): a line with
//   too few or too many values is an error at that line. Integer properties
//   need integer tokens within the type's range; float properties are parsed
//   as float (correctly rounded), double as double; "nan" and "inf" are
//   accepted here (mesh_from_ply rejects them in coordinates).
// - Trailing data: bytes after the last element are an error (binary), as is
//   anything but whitespace (ascii): the header's counts were too small.
PlyData parse_ply(std::span<const char> bytes, std::string_view name);

// Reads a PLY file; IoError if it cannot be read, InputError if malformed.
PlyData read_ply(const std::filesystem::path& path);

// Writes a PLY file with every element and property of `data`, in `format`
// (data.format is ignored). Values are converted to each property's type;
// ascii output uses the shortest text that reads back exactly, so every
// format round-trips exactly. InputError naming the path, element, item and
// property when a value does not fit its type (integer types: an integer in
// range; float: within float range), when the arrays do not match the counts,
// or when a name has blanks or a comment a line break; `path` is then
// left as it was.
void write_ply(const PlyData& data, const std::filesystem::path& path, PlyFormat format);

// The mesh file formats, chosen by extension (case-insensitive).
enum class MeshFormat { kPly, kObj, kOff, kStl };
// The extensions read_mesh and write_mesh know, for cli::check_output_path.
inline const std::initializer_list<std::string_view> kMeshExtensions = {".ply", ".obj", ".off", ".stl"};
// The format of `path` by its extension, or none.
std::optional<MeshFormat> mesh_format_of(const std::filesystem::path& path);

// Reads a triangle mesh, the format chosen by the extension: .ply, .obj,
// .off or .stl (any case); InputError naming the path for another one,
// IoError if the file cannot be read, InputError naming the file and the
// place (line, element, triangle, byte offset) if it is malformed.
// Polygons are triangulated as fans from their first corner (which keeps
// their orientation). Messages name the path as given.
Mesh read_mesh(const std::filesystem::path& path);
// The same from bytes in memory; `name` is used in messages only.
Mesh parse_mesh(std::span<const char> bytes, MeshFormat format, std::string_view name);

// PLY: element "vertex" with float/double x, y, z (other properties
// skipped), element "face" with a list property "vertex_indices" or
// "vertex_index" (faces with fewer than 3 vertices are an error).
// Non-finite coordinates and out-of-range indices are errors. Other
// elements are skipped; a file with no "face" element gives a mesh without
// triangles (a range scan's points).
Mesh mesh_from_ply(const PlyData& data, std::string_view name);

// Wavefront OBJ: "v x y z" (also x y z w, divided by w, and x y z r g b
// [a], colours skipped) and "f" with corners v, v/vt, v//vn or v/vt/vn,
// 1-based or negative (counting back from the latest); vt and vn indices
// are checked against the texture coordinates and normals so far, vertex
// indices against all vertices of the file. Comments (#), groups, objects,
// smoothing groups, materials, lines and points are skipped; free-form
// geometry (curv, surf, ...) and unknown keywords are errors.
// "FILE:LINE: what", e.g. "m.obj:12: face vertex index 9 > vertex count 8".
Mesh parse_obj(std::span<const char> bytes, std::string_view name);

// OFF (also COFF, NOFF, CNOFF: the extra values after x y z are skipped):
// the header word, the counts "V F [E]" on its line or the next, V vertex
// lines, F face lines "n i0 .. i(n-1) [colour]" with 0-based indices;
// comments (#) and blank lines anywhere. Counts are checked against the
// bytes that follow before anything is reserved; data after the last face
// is an error. Binary OFF is refused. "FILE:LINE: what".
Mesh parse_off(std::span<const char> bytes, std::string_view name);

// STL, binary or ascii: binary when the file is exactly 84 + 50 * n bytes
// for the triangle count n in its header (whatever its first bytes say: a
// binary header may begin with "solid"), ascii when it begins with "solid",
// otherwise an error giving both sizes. Ascii errors name the line and the
// facet, binary ones the triangle and byte offset. Corners with exactly
// equal positions are welded into one vertex (numbered in order of first
// appearance, -0 equal to +0), so that a closed surface reads as closed;
// facet normals are ignored.
Mesh parse_stl(std::span<const char> bytes, std::string_view name);

struct MeshWriteOptions {
  PlyFormat format = PlyFormat::kBinaryLittleEndian;  // PLY only
  bool stl_ascii = false;                             // STL only: ascii instead of binary
  // PLY only: one value per vertex, written as the vertex property `float
  // quality` (MeshLab colours by it), e.g. the distance to the nearest scan
  // point of `reconstruct --evaluate`; empty = none. InputError naming the
  // path if its size is not the vertex count, or if given for another format.
  std::span<const float> vertex_quality = {};
};

// Writes a mesh as PLY (vertex x y z float32, face vertex_indices
// uchar/int32 list). Mesh writers throw InputError naming the path for an
// index >= vertex count or a non-finite position (nothing is written).
void write_mesh_ply(const Mesh& mesh, const std::filesystem::path& path, const MeshWriteOptions& options = {});

// Writes a mesh as Wavefront OBJ ("v x y z" and "f a b c", 1-based).
void write_mesh_obj(const Mesh& mesh, const std::filesystem::path& path);

// Writes a mesh as OFF ("OFF", "V F 0", vertices, "3 a b c").
void write_mesh_off(const Mesh& mesh, const std::filesystem::path& path);

// Writes a mesh as STL, binary (little endian, 80-byte header) or ascii;
// each facet's normal is that of its corners (right-hand rule). Vertices
// no triangle uses are not written (STL has no vertex list).
void write_mesh_stl(const Mesh& mesh, const std::filesystem::path& path, bool ascii = false);

// Writes by extension: .ply, .obj, .off or .stl (any case); anything else
// throws InputError naming the path.
void write_mesh(const Mesh& mesh, const std::filesystem::path& path, const MeshWriteOptions& options = {});

}  // namespace holefill::io
