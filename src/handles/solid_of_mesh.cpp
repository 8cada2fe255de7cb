// Voxelising a closed mesh by the parity of ray crossings along x, one
// sorted list of crossings per (y, z) line.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "handles/handles.h"

namespace holefill::handles {

namespace {
// A number for a message, as %g writes it: 0.0005, 1e-300 (std::to_string
// would write 0.000500 and 0.000000).
std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}
}  // namespace

MeshSolidGrid solid_grid_of_mesh(const Mesh& mesh, double voxel_size_m, int margin_voxels) {
  if (!(voxel_size_m > 0) || !std::isfinite(voxel_size_m))
    throw InputError("voxel_size_m: " + number(voxel_size_m) + " is not a length > 0");
  if (mesh.triangles.empty()) throw InputError("the mesh has no faces");
  std::array<double, 3> lo, hi;
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  for (const auto& t : mesh.triangles)
    for (std::uint32_t v : t) {
      if (v >= mesh.positions.size())
        throw InputError("vertex index " + std::to_string(v) + " >= vertex count " +
                         std::to_string(mesh.positions.size()));
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], double{mesh.positions[v][a]});
        hi[a] = std::max(hi[a], double{mesh.positions[v][a]});
      }
    }
  std::array<double, 3> origin{};
  std::array<int, 3> n{};
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(lo[a]) || !std::isfinite(hi[a])) throw InputError("a vertex is not finite");
    origin[a] = lo[a] - margin_voxels * voxel_size_m;
    const double cells = std::ceil((hi[a] - lo[a]) / voxel_size_m) + 2.0 * margin_voxels + 1;
    if (!(cells <= volume::kMaxDimension))
      throw InputError("voxel_size_m: " + number(voxel_size_m) + " m gives more than " +
                       std::to_string(volume::kMaxDimension) + " voxels along " + "xyz"[a] + " (" + number(cells) +
                       ": the mesh spans " + number(hi[a] - lo[a]) + " m)");
    n[a] = static_cast<int>(cells);
  }
  return {Dims{n[0], n[1], n[2]}, origin};
}

std::uint64_t estimate_solid_of_mesh_bytes(const Mesh& mesh, double voxel_size_m, int margin_voxels) {
  const MeshSolidGrid grid = solid_grid_of_mesh(mesh, voxel_size_m, margin_voxels);
  const Dims dims = grid.dims;
  // The crossings: at most the lattice points of each face's (y, z) box.
  double crossings = 0;
  for (const auto& t : mesh.triangles) {
    double y0 = std::numeric_limits<double>::infinity(), y1 = -y0, z0 = y0, z1 = -y0;
    for (std::uint32_t v : t) {
      y0 = std::min(y0, double{mesh.positions[v][1]});
      y1 = std::max(y1, double{mesh.positions[v][1]});
      z0 = std::min(z0, double{mesh.positions[v][2]});
      z1 = std::max(z1, double{mesh.positions[v][2]});
    }
    crossings += (std::floor((y1 - y0) / voxel_size_m) + 1) * (std::floor((z1 - z0) / voxel_size_m) + 1);
  }
  const double lines = static_cast<double>(dims.y) * static_cast<double>(dims.z);
  // The line index, each crossing (16 bytes in the sorted list, and a run
  // of a few bytes in its line) and one decoded line.
  const double bytes =
      lines * sizeof(volume::EncodedLine) + crossings * 24 + static_cast<double>(dims.x) * sizeof(volume::Element);
  return bytes < 1.8e19 ? static_cast<std::uint64_t>(bytes) : std::numeric_limits<std::uint64_t>::max();
}

volume::Volume solid_of_mesh(const Mesh& mesh, double voxel_size_m, int margin_voxels) {
  const MeshSolidGrid grid = solid_grid_of_mesh(mesh, voxel_size_m, margin_voxels);
  const Dims dims = grid.dims;
  const std::array<double, 3> origin = grid.origin_m;
  // Lines sample at voxel centres nudged by an irrational fraction of a
  // voxel, so that no ray passes exactly through a vertex or an edge of a
  // mesh that lives on a grid (marching cubes output does).
  const double nudge_y = 1e-3 * std::numbers::sqrt2, nudge_z = 1e-3 * std::numbers::pi;
  std::vector<std::pair<std::int64_t, float>> crossings;  // (line y + ny * z, x in voxels)
  for (const auto& t : mesh.triangles) {
    std::array<std::array<double, 3>, 3> p;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) p[k][a] = (mesh.positions[t[k]][a] - origin[a]) / voxel_size_m;
    const double y0 = std::min({p[0][1], p[1][1], p[2][1]}), y1 = std::max({p[0][1], p[1][1], p[2][1]});
    const double z0 = std::min({p[0][2], p[1][2], p[2][2]}), z1 = std::max({p[0][2], p[1][2], p[2][2]});
    // The triangle's projection onto (y, z), by barycentric coordinates.
    const double d = (p[1][1] - p[0][1]) * (p[2][2] - p[0][2]) - (p[2][1] - p[0][1]) * (p[1][2] - p[0][2]);
    if (d == 0) continue;  // seen edge-on from x: crossed by no ray
    for (int z = static_cast<int>(std::ceil(z0 - nudge_z)); z + nudge_z <= z1; ++z)
      for (int y = static_cast<int>(std::ceil(y0 - nudge_y)); y + nudge_y <= y1; ++y) {
        const double qy = y + nudge_y, qz = z + nudge_z;
        const double b1 = ((qy - p[0][1]) * (p[2][2] - p[0][2]) - (p[2][1] - p[0][1]) * (qz - p[0][2])) / d;
        const double b2 = ((p[1][1] - p[0][1]) * (qz - p[0][2]) - (qy - p[0][1]) * (p[1][2] - p[0][2])) / d;
        if (b1 < 0 || b2 < 0 || b1 + b2 > 1) continue;
        const double x = p[0][0] + b1 * (p[1][0] - p[0][0]) + b2 * (p[2][0] - p[0][0]);
        if (y >= 0 && y < dims.y && z >= 0 && z < dims.z)
          crossings.emplace_back(y + std::int64_t{dims.y} * z, static_cast<float>(x));
      }
  }
  std::sort(crossings.begin(), crossings.end());
  volume::Volume out(dims, voxel_size_m, origin, volume::Element::empty());
  std::vector<volume::Element> line(static_cast<std::size_t>(dims.x));
  for (std::size_t k = 0; k < crossings.size();) {
    std::size_t e = k;
    while (e < crossings.size() && crossings[e].first == crossings[k].first) ++e;
    std::fill(line.begin(), line.end(), volume::Element::empty());
    // Inside between the 1st and 2nd crossing, the 3rd and 4th, ...
    for (std::size_t c = k; c + 1 < e; c += 2) {
      const int from = std::max(0, static_cast<int>(std::ceil(crossings[c].second)));
      const int to = std::min(dims.x - 1, static_cast<int>(std::floor(crossings[c + 1].second)));
      for (int x = from; x <= to; ++x) line[x] = volume::Element::unseen();
    }
    const auto yz = crossings[k].first;
    out.write_line(static_cast<int>(yz % dims.y), static_cast<int>(yz / dims.y), line);
    k = e;
  }
  return out;
}

volume::Volume evidence_free_like(const volume::Volume& v) {
  return volume::Volume(v.dims(), v.voxel_size_m(), v.origin_m(), volume::Element::unseen());
}

}  // namespace holefill::handles
