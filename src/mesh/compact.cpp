// compact(): drop unreferenced vertices, keeping the order of the others.
#include "mesh/detail/topo_graph.h"
#include "mesh/mesh.h"

namespace holefill::mesh {

Mesh compact(const Mesh& mesh) {
  detail::validate_indices(mesh.triangles, mesh.vertex_count(), "compact");
  std::vector<std::uint32_t> new_index(mesh.vertex_count(), detail::kNone);
  for (const auto& t : mesh.triangles)
    for (std::uint32_t v : t) new_index[v] = 0;
  Mesh out;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    if (new_index[v] == detail::kNone) continue;
    new_index[v] = static_cast<std::uint32_t>(out.positions.size());
    out.positions.push_back(mesh.positions[v]);
  }
  out.triangles.reserve(mesh.face_count());
  for (const auto& t : mesh.triangles) out.triangles.push_back({new_index[t[0]], new_index[t[1]], new_index[t[2]]});
  return out;
}

}  // namespace holefill::mesh
