// The OBJ, OFF and STL mesh readers and the OFF and STL writers. Hostile
// input is the normal case (the readers are fuzzed): counts are checked
// against the bytes that follow before anything is reserved, and every error
// names the file and the line (text) or byte offset and triangle (binary).
#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "io/detail/ply_types.h"
#include "io/detail/text_lines.h"
#include "io/io.h"

namespace holefill::io {

namespace {

using detail::LineReader;
using detail::NumberStatus;
using detail::Tokens;

constexpr std::size_t kMaxVertices = std::numeric_limits<std::uint32_t>::max();

std::string number_problem(NumberStatus status) {
  switch (status) {
    case NumberStatus::kNotANumber: return "is not a number";
    case NumberStatus::kOutOfRange: return "is out of range for float";
    case NumberStatus::kNotFinite: return "is not finite";
    case NumberStatus::kOk: break;
  }
  return "?";
}

// Fan from the first corner: keeps the polygon's orientation, exact for
// convex polygons (what OBJ and OFF writers emit).
void add_fan(std::vector<std::array<std::uint32_t, 3>>& triangles, const std::vector<std::uint32_t>& polygon) {
  for (std::size_t k = 1; k + 1 < polygon.size(); ++k) triangles.push_back({polygon[0], polygon[k], polygon[k + 1]});
}

// ----------------------------------------------------------------- OBJ

class ObjParser {
 public:
  ObjParser(std::span<const char> bytes, std::string_view name) : text_(bytes.data(), bytes.size()), name_(name) {}

  Mesh parse() {
    LineReader lines(text_);
    std::string_view line;
    std::vector<std::uint32_t> polygon;
    while (lines.next(line)) {
      line_ = lines.line_number();
      Tokens tokens(line, '#');
      const std::string_view keyword = tokens.next();
      if (keyword.empty()) continue;
      if (keyword == "v") {
        parse_vertex(tokens);
      } else if (keyword == "vt") {
        ++texcoords_;
      } else if (keyword == "vn") {
        ++normals_;
      } else if (keyword == "f" || keyword == "fo") {
        parse_face(tokens, polygon);
      } else if (keyword == "vp" || keyword == "l" || keyword == "p" || keyword == "o" || keyword == "g" ||
                 keyword == "s" || keyword == "mg" || keyword == "usemtl" || keyword == "mtllib" ||
                 keyword == "usemap" || keyword == "maplib" || keyword == "lod" || keyword == "shadow_obj" ||
                 keyword == "trace_obj" || keyword == "bevel" || keyword == "c_interp" || keyword == "d_interp") {
        // Grouping, materials, texture parameters, lines and points: no
        // part of a triangle mesh's shape.
      } else if (keyword == "cstype" || keyword == "curv" || keyword == "curv2" || keyword == "surf" ||
                 keyword == "deg" || keyword == "bmat" || keyword == "step" || keyword == "parm" || keyword == "trim" ||
                 keyword == "hole" || keyword == "scrv" || keyword == "sp" || keyword == "end" || keyword == "con") {
        fail("free-form geometry ('" + detail::quote_token(keyword) + "') is not supported, only polygons");
      } else {
        fail("unknown keyword '" + detail::quote_token(keyword) + "'");
      }
    }
    if (max_index_ > mesh_.positions.size()) {
      line_ = max_index_line_;
      fail("face vertex index " + std::to_string(max_index_) + " > vertex count " +
           std::to_string(mesh_.positions.size()));
    }
    return std::move(mesh_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(name_ + ":" + std::to_string(line_) + ": " + what);
  }

  void parse_vertex(Tokens& tokens) {
    std::array<float, 4> v{0, 0, 0, 1};
    int count = 0;
    for (std::string_view t = tokens.next(); !t.empty(); t = tokens.next(), ++count) {
      if (count >= 7) fail("vertex has more than 7 values (x y z [w] or x y z r g b [a])");
      float f = 0;
      const NumberStatus status = detail::parse_float(t, f);
      if (status != NumberStatus::kOk) {
        fail("vertex " + std::to_string(mesh_.positions.size() + 1) + ": '" + detail::quote_token(t) + "' " +
             number_problem(status));
      }
      if (count < 4) v[count] = f;
    }
    if (count < 3 || count == 5) {
      fail("vertex " + std::to_string(mesh_.positions.size() + 1) + ": " + std::to_string(count) +
           " values, expected x y z [w] or x y z r g b [a]");
    }
    Vec3f p{v[0], v[1], v[2]};
    if (count == 4) {
      // Homogeneous coordinates; w = 0 is a point at infinity.
      if (v[3] == 0) fail("vertex " + std::to_string(mesh_.positions.size() + 1) + ": w is 0");
      p = p / v[3];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        fail("vertex " + std::to_string(mesh_.positions.size() + 1) + ": x/w, y/w, z/w not finite");
    }
    if (mesh_.positions.size() >= kMaxVertices) fail("more vertices than 32-bit indices can address");
    mesh_.positions.push_back(p);
  }

  // One index of a face corner: 1-based, or negative counting back from the
  // last element so far; `count` is how many there are so far.
  std::uint64_t resolve(std::string_view text, std::size_t count, std::string_view what, std::string_view corner) {
    const auto v = detail::parse_integer(text);
    if (!v || *v == 0) {
      fail("face corner '" + detail::quote_token(corner) + "': " + std::string(what) + " index '" +
           detail::quote_token(text) + "' is not a non-zero integer");
    }
    if (*v < 0) {
      // The magnitude in unsigned arithmetic: -*v overflows for -2^63.
      const std::uint64_t back = std::uint64_t{0} - static_cast<std::uint64_t>(*v);
      if (back > count) {
        fail("face corner '" + detail::quote_token(corner) + "': " + std::string(what) + " index " +
             std::to_string(*v) + " reaches before the first of " + std::to_string(count) + " so far");
      }
      return count - back + 1;
    }
    return static_cast<std::uint64_t>(*v);
  }

  void parse_face(Tokens& tokens, std::vector<std::uint32_t>& polygon) {
    polygon.clear();
    for (std::string_view corner = tokens.next(); !corner.empty(); corner = tokens.next()) {
      // v, v/vt, v//vn or v/vt/vn
      const std::size_t s1 = corner.find('/');
      const std::string_view vtext = corner.substr(0, s1);
      const std::uint64_t v = resolve(vtext, mesh_.positions.size(), "vertex", corner);
      if (s1 != std::string_view::npos) {
        const std::string_view rest = corner.substr(s1 + 1);
        const std::size_t s2 = rest.find('/');
        const std::string_view vt = rest.substr(0, s2);
        if (!vt.empty()) check_attribute(resolve(vt, texcoords_, "texture", corner), texcoords_, "texture", corner);
        if (s2 != std::string_view::npos) {
          const std::string_view vn = rest.substr(s2 + 1);
          if (vn.empty() || vn.find('/') != std::string_view::npos)
            fail("face corner '" + detail::quote_token(corner) + "' is not v, v/vt, v//vn or v/vt/vn");
          check_attribute(resolve(vn, normals_, "normal", corner), normals_, "normal", corner);
        } else if (vt.empty()) {
          fail("face corner '" + detail::quote_token(corner) + "' is not v, v/vt, v//vn or v/vt/vn");
        }
      }
      // Positive indices may name vertices defined later in the file; they
      // are checked once the file is read, at the line of the largest.
      if (v > max_index_) {
        max_index_ = v;
        max_index_line_ = line_;
      }
      if (v > kMaxVertices) fail("face vertex index " + std::to_string(v) + " beyond 32-bit indices");
      polygon.push_back(static_cast<std::uint32_t>(v - 1));
    }
    if (polygon.size() < 3) fail("face has " + std::to_string(polygon.size()) + " vertices, a face needs at least 3");
    add_fan(mesh_.triangles, polygon);
  }

  void check_attribute(std::uint64_t index, std::size_t count, std::string_view what, std::string_view corner) {
    if (index > count) {
      fail("face corner '" + detail::quote_token(corner) + "': " + std::string(what) + " index " +
           std::to_string(index) + " > " + std::string(what) + " count " + std::to_string(count) + " so far");
    }
  }

  std::string_view text_;
  std::string name_;
  Mesh mesh_;
  std::size_t line_ = 0;
  std::size_t texcoords_ = 0, normals_ = 0;
  std::uint64_t max_index_ = 0;
  std::size_t max_index_line_ = 0;
};

// ----------------------------------------------------------------- OFF

class OffParser {
 public:
  OffParser(std::span<const char> bytes, std::string_view name)
      : text_(bytes.data(), bytes.size()), name_(name), lines_(text_) {}

  Mesh parse() {
    Tokens first = next_content_line("empty file (no OFF header)");
    const std::string_view keyword = first.next();
    // [C][N]OFF: colours and normals after each vertex's x y z, skipped.
    if (keyword != "OFF" && keyword != "COFF" && keyword != "NOFF" && keyword != "CNOFF") {
      fail("not an OFF file (first word '" + detail::quote_token(keyword) + "', expected OFF)");
    }
    std::array<std::int64_t, 3> counts{};
    int have = 0;
    auto take_counts = [&](Tokens& tokens) {
      for (std::string_view t = tokens.next(); !t.empty(); t = tokens.next()) {
        if (t == "BINARY" && have == 0) fail("binary OFF is not supported");
        if (have == 3) fail("more than three counts (vertices faces edges)");
        const auto v = detail::parse_integer(t);
        if (!v || *v < 0) fail("count '" + detail::quote_token(t) + "' is not a non-negative integer");
        counts[have++] = *v;
      }
    };
    take_counts(first);
    if (have == 0) {
      Tokens second = next_content_line("no counts line (vertices faces edges) after the header");
      take_counts(second);
    }
    if (have < 2) fail("counts line needs the numbers of vertices and faces (and edges)");
    // Each vertex line has at least "0 0 0\n", each face line "3 0 0 0\n".
    const std::uint64_t left = lines_.bytes_left() + 1;
    if (static_cast<std::uint64_t>(counts[0]) > std::min<std::uint64_t>(left / 6, kMaxVertices))
      fail(std::to_string(counts[0]) + " vertices cannot fit in the " + std::to_string(left - 1) +
           " bytes that follow");
    if (static_cast<std::uint64_t>(counts[1]) > left / 8)
      fail(std::to_string(counts[1]) + " faces cannot fit in the " + std::to_string(left - 1) + " bytes that follow");
    const auto nv = static_cast<std::size_t>(counts[0]);
    const auto nf = static_cast<std::size_t>(counts[1]);
    mesh_.positions.reserve(nv);
    mesh_.triangles.reserve(nf);
    for (std::size_t i = 0; i < nv; ++i) {
      Tokens tokens = next_content_line("vertex " + std::to_string(i) + ": the file ends (header says " +
                                        std::to_string(nv) + " vertices)");
      Vec3f p;
      for (int a = 0; a < 3; ++a) {
        const std::string_view t = tokens.next();
        if (t.empty()) fail("vertex " + std::to_string(i) + ": " + std::to_string(a) + " values, expected x y z");
        const NumberStatus status = detail::parse_float(t, p[a]);
        if (status != NumberStatus::kOk)
          fail("vertex " + std::to_string(i) + ": '" + detail::quote_token(t) + "' " + number_problem(status));
      }
      mesh_.positions.push_back(p);
    }
    std::vector<std::uint32_t> polygon;
    for (std::size_t f = 0; f < nf; ++f) {
      Tokens tokens = next_content_line("face " + std::to_string(f) + ": the file ends (header says " +
                                        std::to_string(nf) + " faces)");
      const std::string_view ct = tokens.next();
      const auto n = detail::parse_integer(ct);
      if (!n || *n < 3)
        fail("face " + std::to_string(f) + ": vertex count '" + detail::quote_token(ct) + "' is not an integer >= 3");
      polygon.clear();
      for (std::int64_t k = 0; k < *n; ++k) {
        const std::string_view t = tokens.next();
        if (t.empty())
          fail("face " + std::to_string(f) + ": " + std::to_string(k) + " indices, header of the face says " +
               std::to_string(*n));
        const auto v = detail::parse_integer(t);
        if (!v || *v < 0)
          fail("face " + std::to_string(f) + ": index '" + detail::quote_token(t) + "' is not a non-negative integer");
        if (static_cast<std::uint64_t>(*v) >= nv)
          fail("face " + std::to_string(f) + ": vertex index " + std::to_string(*v) + " >= vertex count " +
               std::to_string(nv));
        polygon.push_back(static_cast<std::uint32_t>(*v));
      }
      // What follows the indices is the face's colour: skipped.
      add_fan(mesh_.triangles, polygon);
    }
    std::string_view rest;
    while (lines_.next(rest)) {
      line_ = lines_.line_number();
      if (!Tokens(rest, '#').at_end()) fail("data after the last face: the header's counts are too small");
    }
    return std::move(mesh_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(name_ + (line_ ? ":" + std::to_string(line_) : std::string()) + ": " + what);
  }

  // The next line with something before its comment; fails with `missing`
  // (at the last line) at the end of the file.
  Tokens next_content_line(const std::string& missing) {
    std::string_view line;
    while (lines_.next(line)) {
      line_ = lines_.line_number();
      Tokens tokens(line, '#');
      if (!tokens.at_end()) return tokens;
    }
    fail(missing);
  }

  std::string_view text_;
  std::string name_;
  LineReader lines_;
  Mesh mesh_;
  std::size_t line_ = 0;
};

// ----------------------------------------------------------------- STL

// Exactly equal positions become one vertex (STL stores each triangle's
// corners separately), numbered in order of first appearance; -0 and +0 are
// equal, as they are as coordinates.
class Welder {
 public:
  explicit Welder(std::size_t corners) { index_.reserve(corners); }
  std::uint32_t add(Vec3f p, Mesh& mesh) {
    for (int a = 0; a < 3; ++a)
      if (p[a] == 0) p[a] = 0;  // -0 -> +0
    Key key{std::bit_cast<std::uint32_t>(p.x), std::bit_cast<std::uint32_t>(p.y), std::bit_cast<std::uint32_t>(p.z)};
    const auto [it, inserted] = index_.try_emplace(key, static_cast<std::uint32_t>(mesh.positions.size()));
    if (inserted) mesh.positions.push_back(p);
    return it->second;
  }

 private:
  struct Key {
    std::uint32_t x, y, z;
    bool operator==(const Key&) const = default;
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      std::uint64_t h = k.x * 0x9E3779B97F4A7C15ull;
      h ^= (h >> 29) + k.y * 0xBF58476D1CE4E5B9ull;
      h ^= (h >> 31) + k.z * 0x94D049BB133111EBull;
      return static_cast<std::size_t>(h ^ (h >> 32));
    }
  };
  std::unordered_map<Key, std::uint32_t, Hash> index_;
};

constexpr std::size_t kStlHeaderBytes = 84;
constexpr std::size_t kStlTriangleBytes = 50;

float load_le_float(const char* p) {
  std::uint32_t bits = 0;
  for (int i = 3; i >= 0; --i) bits = bits << 8 | static_cast<std::uint8_t>(p[i]);
  return std::bit_cast<float>(bits);
}
std::uint32_t load_le_u32(const char* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = v << 8 | static_cast<std::uint8_t>(p[i]);
  return v;
}

Mesh parse_binary_stl(std::span<const char> bytes, const std::string& name, std::uint64_t n) {
  if (n * 3 > kMaxVertices) throw InputError(name + ": binary STL: " + std::to_string(n) + " triangles: too many");
  Mesh mesh;
  mesh.triangles.reserve(n);
  Welder welder(n * 3);
  for (std::uint64_t t = 0; t < n; ++t) {
    const std::size_t at = kStlHeaderBytes + t * kStlTriangleBytes;
    std::array<std::uint32_t, 3> tri{};
    for (int c = 0; c < 3; ++c) {
      Vec3f p;
      for (int a = 0; a < 3; ++a) {
        const std::size_t offset = at + 12 + 12 * c + 4 * a;
        p[a] = load_le_float(bytes.data() + offset);
        if (!std::isfinite(p[a])) {
          throw InputError(name + ": binary STL: triangle " + std::to_string(t) + ", vertex " + std::to_string(c) +
                           ": coordinate not finite (byte offset " + std::to_string(offset) + ")");
        }
      }
      tri[c] = welder.add(p, mesh);
    }
    mesh.triangles.push_back(tri);
  }
  return mesh;
}

class AsciiStlParser {
 public:
  AsciiStlParser(std::span<const char> bytes, std::string_view name)
      : text_(bytes.data(), bytes.size()), name_(name), lines_(text_), welder_(0) {}

  Mesh parse() {
    // solid NAME { facet normal n n n / outer loop / vertex x y z (3) /
    // endloop / endfacet } endsolid NAME; one or more solids.
    std::string_view word = next_word();
    if (word != "solid") fail("not an ascii STL file (expected 'solid')");
    skip_rest_of_line();
    std::size_t facet = 0;
    while (true) {
      word = next_word();
      if (word.empty()) fail("the file ends inside a solid (no endsolid)");
      if (word == "endsolid") {
        skip_rest_of_line();
        word = next_word();
        if (word.empty()) break;
        if (word != "solid") fail("'" + detail::quote_token(word) + "' after endsolid, expected solid or the end");
        skip_rest_of_line();
        continue;
      }
      if (word != "facet")
        fail("facet " + std::to_string(facet) + ": expected 'facet', found '" + detail::quote_token(word) + "'");
      expect("normal", facet);
      for (int a = 0; a < 3; ++a) (void)number(facet, "normal");
      expect("outer", facet);
      expect("loop", facet);
      std::array<std::uint32_t, 3> tri{};
      for (int c = 0; c < 3; ++c) {
        expect("vertex", facet);
        Vec3f p;
        for (int a = 0; a < 3; ++a) p[a] = number(facet, "vertex");
        if (mesh_.positions.size() >= kMaxVertices) fail("more vertices than 32-bit indices can address");
        tri[c] = welder_.add(p, mesh_);
      }
      const std::string_view after = next_word();
      if (after == "vertex")
        fail("facet " + std::to_string(facet) + ": more than 3 vertices (STL facets are triangles)");
      if (after != "endloop")
        fail("facet " + std::to_string(facet) + ": expected 'endloop', found '" + detail::quote_token(after) + "'");
      expect("endfacet", facet);
      mesh_.triangles.push_back(tri);
      ++facet;
    }
    return std::move(mesh_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(name_ + ":" + std::to_string(line_) + ": " + what);
  }

  // The next blank-separated word across lines; empty at the end.
  std::string_view next_word() {
    while (true) {
      const std::string_view w = tokens_.next();
      if (!w.empty()) return w;
      std::string_view line;
      if (!lines_.next(line)) return {};
      line_ = lines_.line_number();
      tokens_ = Tokens(line, 0);
    }
  }
  void skip_rest_of_line() { tokens_ = Tokens({}, 0); }

  void expect(std::string_view keyword, std::size_t facet) {
    const std::string_view w = next_word();
    if (w != keyword)
      fail("facet " + std::to_string(facet) + ": expected '" + std::string(keyword) + "', found '" +
           detail::quote_token(w) + "'");
  }
  float number(std::size_t facet, std::string_view what) {
    const std::string_view w = next_word();
    float f = 0;
    const NumberStatus status = detail::parse_float(w, f);
    if (status != NumberStatus::kOk)
      fail("facet " + std::to_string(facet) + ", " + std::string(what) + ": '" + detail::quote_token(w) + "' " +
           number_problem(status));
    return f;
  }

  std::string_view text_;
  std::string name_;
  LineReader lines_;
  Tokens tokens_{{}, 0};
  Welder welder_;
  Mesh mesh_;
  std::size_t line_ = 0;
};

bool starts_with_solid(std::span<const char> bytes) {
  std::size_t i = 0;
  while (i < bytes.size() && (detail::is_blank(bytes[i]) || bytes[i] == '\n')) ++i;
  return bytes.size() - i >= 5 && std::memcmp(bytes.data() + i, "solid", 5) == 0;
}

}  // namespace

Mesh parse_obj(std::span<const char> bytes, std::string_view name) { return ObjParser(bytes, name).parse(); }

Mesh parse_off(std::span<const char> bytes, std::string_view name) { return OffParser(bytes, name).parse(); }

Mesh parse_stl(std::span<const char> bytes, std::string_view name) {
  const std::string file(name);
  // The size decides: a binary file may begin with "solid" too (many
  // writers put the solid's name in the 80-byte header).
  if (bytes.size() >= kStlHeaderBytes) {
    const std::uint64_t n = load_le_u32(bytes.data() + 80);
    if (kStlHeaderBytes + kStlTriangleBytes * n == bytes.size()) return parse_binary_stl(bytes, file, n);
    if (!starts_with_solid(bytes)) {
      throw InputError(file + ": binary STL: header says " + std::to_string(n) + " triangles (" +
                       std::to_string(kStlHeaderBytes + kStlTriangleBytes * n) + " bytes), the file has " +
                       std::to_string(bytes.size()) + " bytes");
    }
  } else if (!starts_with_solid(bytes)) {
    throw InputError(file + ": not an STL file: " + std::to_string(bytes.size()) +
                     " bytes, shorter than a binary STL header (84) and not ascii ('solid')");
  }
  return AsciiStlParser(bytes, name).parse();
}

std::optional<MeshFormat> mesh_format_of(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".ply") return MeshFormat::kPly;
  if (ext == ".obj") return MeshFormat::kObj;
  if (ext == ".off") return MeshFormat::kOff;
  if (ext == ".stl") return MeshFormat::kStl;
  return std::nullopt;
}

Mesh parse_mesh(std::span<const char> bytes, MeshFormat format, std::string_view name) {
  switch (format) {
    case MeshFormat::kPly: return mesh_from_ply(parse_ply(bytes, name), name);
    case MeshFormat::kObj: return parse_obj(bytes, name);
    case MeshFormat::kOff: return parse_off(bytes, name);
    case MeshFormat::kStl: return parse_stl(bytes, name);
  }
  throw InputError(std::string(name) + ": unknown mesh format");
}

Mesh read_mesh(const std::filesystem::path& path) {
  const std::optional<MeshFormat> format = mesh_format_of(path);
  if (!format) {
    throw InputError(path.string() + ": unknown mesh file extension '" + path.extension().string() +
                     "' (use .ply, .obj, .off or .stl)");
  }
  if (*format == MeshFormat::kPly) {
    // The file's bytes are let go before the mesh is built: the peak is
    // the larger of bytes + PlyData and PlyData + mesh, not all three.
    PlyData data = read_ply(path);
    return mesh_from_ply(data, path.string());
  }
  const std::vector<char> bytes = read_file_bytes(path);
  return parse_mesh(bytes, *format, path.string());
}

void write_mesh_off(const Mesh& mesh, const std::filesystem::path& path) {
  detail::check_mesh_for_writing(mesh, path);
  write_file_atomically(path, [&](std::ostream& out) {
    detail::OutBuffer buffer(out);
    buffer.append("OFF\n" + std::to_string(mesh.vertex_count()) + " " + std::to_string(mesh.face_count()) + " 0\n");
    for (const Vec3f& p : mesh.positions) {
      buffer.append_numbers(p.x, p.y, p.z);
      buffer.append('\n');
    }
    for (const auto& t : mesh.triangles) {
      buffer.append("3 ");
      buffer.append_numbers(t[0], t[1], t[2]);
      buffer.append('\n');
    }
    buffer.flush();
  });
}

void write_mesh_stl(const Mesh& mesh, const std::filesystem::path& path, bool ascii) {
  detail::check_mesh_for_writing(mesh, path);
  if (!ascii && mesh.face_count() > std::numeric_limits<std::uint32_t>::max())
    throw InputError(path.string() + ": " + std::to_string(mesh.face_count()) + " triangles do not fit binary STL");
  constexpr bool kSwap = std::endian::native == std::endian::big;
  write_file_atomically(path, [&](std::ostream& out) {
    detail::OutBuffer buffer(out);
    if (ascii) {
      buffer.append("solid holefill\n");
    } else {
      std::string header = "binary STL written by holefill";
      header.resize(80, ' ');
      buffer.append(header);
      buffer.append_binary(static_cast<std::uint32_t>(mesh.face_count()), kSwap);
    }
    for (const auto& t : mesh.triangles) {
      const Vec3f a = mesh.positions[t[0]], b = mesh.positions[t[1]], c = mesh.positions[t[2]];
      const Vec3f n = normalized(cross(b - a, c - a));
      if (ascii) {
        buffer.append("facet normal ");
        for (int k = 0; k < 3; ++k) {
          if (k) buffer.append(' ');
          buffer.append_number(n[k]);
        }
        buffer.append("\nouter loop\n");
        for (const Vec3f& p : {a, b, c}) {
          buffer.append("vertex ");
          buffer.append_numbers(p.x, p.y, p.z);
          buffer.append('\n');
        }
        buffer.append("endloop\nendfacet\n");
      } else {
        for (const Vec3f& p : {n, a, b, c}) {
          buffer.append_binary(p.x, kSwap);
          buffer.append_binary(p.y, kSwap);
          buffer.append_binary(p.z, kSwap);
        }
        buffer.append_binary(std::uint16_t{0}, kSwap);
      }
    }
    if (ascii) buffer.append("endsolid holefill\n");
    buffer.flush();
  });
}

}  // namespace holefill::io
