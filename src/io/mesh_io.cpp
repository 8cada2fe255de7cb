// Mesh-level I/O on top of the generic PLY reader, and the OBJ writer.
#include <algorithm>
#include <array>
#include <cctype>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <limits>
#include <string>

#include "io/detail/ply_types.h"
#include "io/io.h"

namespace holefill::io {

namespace detail {

void check_mesh_for_writing(const Mesh& mesh, const std::filesystem::path& path) {
  const std::size_t n = mesh.vertex_count();
  for (std::size_t v = 0; v < n; ++v) {
    const Vec3f p = mesh.positions[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      throw InputError(path.string() + ": vertex " + std::to_string(v) + ": position not finite");
    }
  }
  for (std::size_t f = 0; f < mesh.face_count(); ++f) {
    for (const std::uint32_t v : mesh.triangles[f]) {
      if (v >= n) {
        throw InputError(path.string() + ": face " + std::to_string(f) + ": vertex index " + std::to_string(v) +
                         " >= vertex count " + std::to_string(n));
      }
    }
  }
}

}  // namespace detail

namespace {

std::string number_text(double v) {
  char text[64];
  const auto result = std::to_chars(text, text + sizeof(text), v);
  return std::string(text, result.ptr);
}

[[noreturn]] void fail(const std::string& file, const std::string& what) { throw InputError(file + ": " + what); }

}  // namespace

Mesh mesh_from_ply(const PlyData& data, std::string_view name) {
  const std::string file(name);

  const PlyElement* vertex = data.find("vertex");
  if (!vertex) fail(file, "no element vertex");
  if (vertex->count > std::numeric_limits<std::uint32_t>::max()) {
    fail(file, "element vertex: " + std::to_string(vertex->count) + " vertices do not fit 32-bit indices");
  }
  const std::size_t n = vertex->count;
  std::array<const PlyProperty*, 3> axes{};
  constexpr std::array<std::string_view, 3> kAxisNames{"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    axes[a] = vertex->find(kAxisNames[a]);
    if (!axes[a] || axes[a]->is_list) fail(file, "element vertex: no scalar property " + std::string(kAxisNames[a]));
    if (axes[a]->values.size() != n) {
      fail(file, "element vertex, property " + std::string(kAxisNames[a]) + ": " +
                     std::to_string(axes[a]->values.size()) + " values for " + std::to_string(n) + " vertices");
    }
  }

  Mesh mesh;
  mesh.positions.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      const double v = axes[a]->values[i];
      // A double beyond float range would become infinite as a float.
      if (!std::isfinite(v) || !detail::rounds_to_finite_float(v)) {
        fail(file, "element vertex " + std::to_string(i) + ", property " + std::string(kAxisNames[a]) + ": not finite");
      }
      mesh.positions[i][a] = static_cast<float>(v);
    }
  }

  const PlyElement* face = data.find("face");
  if (!face) return mesh;  // a point set
  const PlyProperty* indices = face->find("vertex_indices");
  if (!indices) indices = face->find("vertex_index");
  if (!indices && face->count == 0) return mesh;  // an empty, undescribed face element
  if (!indices || !indices->is_list) fail(file, "element face: no list property vertex_indices or vertex_index");
  const std::string place = "element face, property " + indices->name;
  if (indices->offsets.size() != face->count + 1 || indices->offsets.back() > indices->values.size()) {
    fail(file, place + ": list offsets do not match the face count");
  }
  std::size_t triangle_count = 0;
  for (std::size_t f = 0; f < face->count; ++f) {
    const std::uint64_t begin = indices->offsets[f];
    const std::uint64_t end = indices->offsets[f + 1];
    if (end < begin) fail(file, place + ": list offsets decrease at face " + std::to_string(f));
    if (end - begin < 3) {
      fail(file, "element face " + std::to_string(f) + ": " + std::to_string(end - begin) +
                     " vertices, a face needs at least 3");
    }
    triangle_count += end - begin - 2;
  }
  mesh.triangles.reserve(triangle_count);
  std::vector<std::uint32_t> polygon;
  for (std::size_t f = 0; f < face->count; ++f) {
    polygon.clear();
    for (std::uint64_t k = indices->offsets[f]; k < indices->offsets[f + 1]; ++k) {
      const double v = indices->values[k];
      if (!(v >= 0) || v != std::trunc(v)) {
        fail(file, "element face " + std::to_string(f) + ": vertex index " + number_text(v) +
                       " is not a non-negative integer");
      }
      if (v >= static_cast<double>(n)) {
        fail(file, "element face " + std::to_string(f) + ": vertex index " + number_text(v) + " >= vertex count " +
                       std::to_string(n));
      }
      polygon.push_back(static_cast<std::uint32_t>(v));
    }
    // A fan from the first corner: exact for the convex polygons scanners
    // and zipper write, and keeps the polygon's orientation.
    for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
      mesh.triangles.push_back({polygon[0], polygon[k], polygon[k + 1]});
    }
  }
  return mesh;
}

void write_mesh_obj(const Mesh& mesh, const std::filesystem::path& path) {
  detail::check_mesh_for_writing(mesh, path);
  write_file_atomically(path, [&](std::ostream& out) {
    detail::OutBuffer buffer(out);
    for (const Vec3f& p : mesh.positions) {
      buffer.append("v ");
      buffer.append_numbers(p.x, p.y, p.z);
      buffer.append('\n');
    }
    for (const auto& t : mesh.triangles) {
      buffer.append('f');
      for (const std::uint32_t v : t) {
        buffer.append(' ');
        buffer.append_number(std::uint64_t{v} + 1);
      }
      buffer.append('\n');
    }
    buffer.flush();
  });
}

void write_mesh(const Mesh& mesh, const std::filesystem::path& path, const MeshWriteOptions& options) {
  const std::optional<MeshFormat> format = mesh_format_of(path);
  if (!format) {
    throw InputError(path.string() + ": unknown mesh file extension '" + path.extension().string() +
                     "' (use .ply, .obj, .off or .stl)");
  }
  if (*format != MeshFormat::kPly && !options.vertex_quality.empty())
    throw InputError(path.string() + ": per-vertex quality is written to PLY only");
  switch (*format) {
    case MeshFormat::kPly: return write_mesh_ply(mesh, path, options);
    case MeshFormat::kObj: return write_mesh_obj(mesh, path);
    case MeshFormat::kOff: return write_mesh_off(mesh, path);
    case MeshFormat::kStl: return write_mesh_stl(mesh, path, options.stl_ascii);
  }
}

}  // namespace holefill::io
