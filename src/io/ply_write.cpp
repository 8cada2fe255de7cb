// PLY writers: the generic one (every element and property of a PlyData)
// and the mesh one, which writes straight from the Mesh arrays instead of
// copying them into doubles first.
#include <bit>
#include <cmath>
#include <string>

#include "io/detail/ply_types.h"
#include "io/io.h"

namespace holefill::io {
namespace {

constexpr bool kHostIsBigEndian = std::endian::native == std::endian::big;

bool needs_swap(PlyFormat format) {
  return format == PlyFormat::kBinaryBigEndian ? !kHostIsBigEndian : kHostIsBigEndian;
}

std::string_view format_name(PlyFormat format) {
  switch (format) {
    case PlyFormat::kAscii: return "ascii";
    case PlyFormat::kBinaryLittleEndian: return "binary_little_endian";
    case PlyFormat::kBinaryBigEndian: return "binary_big_endian";
  }
  return "?";
}

bool has_blank(std::string_view s) { return s.find_first_of(" \t\r\n\v\f") != std::string_view::npos; }

class PlyWriter {
 public:
  PlyWriter(const PlyData& data, const std::filesystem::path& path, PlyFormat format)
      : data_(data), path_(path.string()), format_(format), swap_(needs_swap(format)) {}

  // Shape errors are found before the file is opened; value errors (a value
  // that does not fit its type) while writing, which then leaves no file.
  void validate() const {
    for (const auto& text : data_.comments) check_line_text(text, "comment");
    for (const auto& text : data_.obj_info) check_line_text(text, "obj_info");
    for (const PlyElement& e : data_.elements) {
      if (e.name.empty() || has_blank(e.name)) fail("element name '" + e.name + "' is empty or has blanks");
      for (const PlyProperty& p : e.properties) {
        const std::string place = "element " + e.name + ", property " + p.name;
        if (p.name.empty() || has_blank(p.name)) fail(place + ": name is empty or has blanks");
        if (!p.is_list) {
          if (p.values.size() != e.count) {
            fail(place + ": " + std::to_string(p.values.size()) + " values for " + std::to_string(e.count) + " items");
          }
          continue;
        }
        if (!detail::is_integer(p.count_type)) fail(place + ": list count type is not an integer type");
        if (p.offsets.size() != e.count + 1 || p.offsets.front() != 0 || p.offsets.back() != p.values.size()) {
          fail(place + ": offsets must have count + 1 entries from 0 to the number of values");
        }
        for (std::size_t i = 0; i < e.count; ++i) {
          if (p.offsets[i + 1] < p.offsets[i]) fail(place + ": offsets decrease at item " + std::to_string(i));
        }
      }
      if (e.count > 0 && e.properties.empty()) fail("element " + e.name + " has items but no properties");
    }
  }

  void write(std::ostream& out) {
    detail::OutBuffer buffer(out);
    write_header(buffer);
    for (const PlyElement& e : data_.elements) {
      for (std::size_t i = 0; i < e.count; ++i) {
        bool first = true;
        for (const PlyProperty& p : e.properties) {
          if (!p.is_list) {
            put(buffer, p.type, p.values[i], e, i, p, first);
            continue;
          }
          const std::uint64_t begin = p.offsets[i];
          const std::uint64_t end = p.offsets[i + 1];
          put(buffer, p.count_type, static_cast<double>(end - begin), e, i, p, first);
          for (std::uint64_t k = begin; k < end; ++k) put(buffer, p.type, p.values[k], e, i, p, first);
        }
        if (format_ == PlyFormat::kAscii) buffer.append('\n');
      }
    }
    buffer.flush();
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw InputError(path_ + ": " + what); }

  void check_line_text(const std::string& text, std::string_view keyword) const {
    if (text.find_first_of("\r\n") != std::string::npos) {
      fail(std::string(keyword) + " '" + detail::quote_token(text) + "' contains a line break");
    }
  }

  void write_header(detail::OutBuffer& buffer) const {
    buffer.append("ply\nformat ");
    buffer.append(format_name(format_));
    buffer.append(" 1.0\n");
    for (const auto& text : data_.comments) {
      buffer.append("comment ");
      buffer.append(text);
      buffer.append('\n');
    }
    for (const auto& text : data_.obj_info) {
      buffer.append("obj_info ");
      buffer.append(text);
      buffer.append('\n');
    }
    for (const PlyElement& e : data_.elements) {
      buffer.append("element " + e.name + " " + std::to_string(e.count) + "\n");
      for (const PlyProperty& p : e.properties) {
        buffer.append("property ");
        if (p.is_list) {
          buffer.append("list ");
          buffer.append(detail::type_name(p.count_type));
          buffer.append(' ');
        }
        buffer.append(detail::type_name(p.type));
        buffer.append(' ');
        buffer.append(p.name);
        buffer.append('\n');
      }
    }
    buffer.append("end_header\n");
  }

  void put(detail::OutBuffer& buffer, PlyType type, double v, const PlyElement& e, std::size_t item,
           const PlyProperty& p, bool& first) const {
    const auto bad = [&](std::string_view why) {
      fail("element " + e.name + " " + std::to_string(item) + ", property " + p.name + ": value " + std::to_string(v) +
           " " + std::string(why) + " " + std::string(detail::type_name(type)));
    };
    if (detail::is_integer(type)) {
      // Also rejects NaN: the comparisons are false.
      if (!(v >= detail::type_min(type) && v <= detail::type_max(type))) bad("does not fit");
      if (v != std::trunc(v)) bad("is not an integer, as needed by");
    } else if (type == PlyType::kFloat32 && std::isfinite(v) && !detail::rounds_to_finite_float(v)) {
      bad("does not fit");
    }
    if (format_ == PlyFormat::kAscii) {
      if (!first) buffer.append(' ');
      first = false;
      switch (type) {
        case PlyType::kFloat32: buffer.append_number(static_cast<float>(v)); break;
        case PlyType::kFloat64: buffer.append_number(v); break;
        default: buffer.append_number(static_cast<std::int64_t>(v)); break;
      }
      return;
    }
    switch (type) {
      case PlyType::kInt8: buffer.append_binary(static_cast<std::int8_t>(v), swap_); break;
      case PlyType::kUInt8: buffer.append_binary(static_cast<std::uint8_t>(v), swap_); break;
      case PlyType::kInt16: buffer.append_binary(static_cast<std::int16_t>(v), swap_); break;
      case PlyType::kUInt16: buffer.append_binary(static_cast<std::uint16_t>(v), swap_); break;
      case PlyType::kInt32: buffer.append_binary(static_cast<std::int32_t>(v), swap_); break;
      case PlyType::kUInt32: buffer.append_binary(static_cast<std::uint32_t>(v), swap_); break;
      case PlyType::kFloat32: buffer.append_binary(static_cast<float>(v), swap_); break;
      case PlyType::kFloat64: buffer.append_binary(v, swap_); break;
    }
  }

  const PlyData& data_;
  std::string path_;
  PlyFormat format_;
  bool swap_;
};

}  // namespace

void write_ply(const PlyData& data, const std::filesystem::path& path, PlyFormat format) {
  PlyWriter writer(data, path, format);
  writer.validate();
  write_file_atomically(path, [&](std::ostream& out) { writer.write(out); });
}

void write_mesh_ply(const Mesh& mesh, const std::filesystem::path& path, const MeshWriteOptions& options) {
  detail::check_mesh_for_writing(mesh, path);
  const std::size_t n = mesh.vertex_count();
  if (n > static_cast<std::size_t>(INT32_MAX)) {
    throw InputError(path.string() + ": " + std::to_string(n) + " vertices do not fit int32 indices");
  }
  const std::span<const float> quality = options.vertex_quality;
  if (!quality.empty() && quality.size() != n) {
    throw InputError(path.string() + ": " + std::to_string(quality.size()) + " quality values for " +
                     std::to_string(n) + " vertices");
  }
  const bool has_quality = !quality.empty();
  const PlyFormat format = options.format;
  const bool swap = needs_swap(format);
  write_file_atomically(path, [&](std::ostream& out) {
    detail::OutBuffer buffer(out);
    buffer.append("ply\nformat ");
    buffer.append(format_name(format));
    buffer.append(" 1.0\nelement vertex " + std::to_string(n) +
                  "\nproperty float x\nproperty float y\nproperty float z\n" +
                  (has_quality ? "property float quality\n" : "") + "element face " +
                  std::to_string(mesh.face_count()) + "\nproperty list uchar int vertex_indices\nend_header\n");
    if (format == PlyFormat::kAscii) {
      for (std::size_t v = 0; v < n; ++v) {
        const Vec3f& p = mesh.positions[v];
        buffer.append_numbers(p.x, p.y, p.z);
        if (has_quality) {
          buffer.append(' ');
          buffer.append_number(quality[v]);
        }
        buffer.append('\n');
      }
      for (const auto& t : mesh.triangles) {
        buffer.append("3 ");
        buffer.append_numbers(t[0], t[1], t[2]);
        buffer.append('\n');
      }
    } else {
      for (std::size_t v = 0; v < n; ++v) {
        const Vec3f& p = mesh.positions[v];
        buffer.append_binary(p.x, swap);
        buffer.append_binary(p.y, swap);
        buffer.append_binary(p.z, swap);
        if (has_quality) buffer.append_binary(quality[v], swap);
      }
      for (const auto& t : mesh.triangles) {
        buffer.append_binary(std::uint8_t{3}, swap);
        for (const std::uint32_t v : t) buffer.append_binary(static_cast<std::int32_t>(v), swap);
      }
    }
    buffer.flush();
  });
}

}  // namespace holefill::io
