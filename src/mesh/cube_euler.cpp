// The marching-cubes surface's Euler characteristic cube by cube, read off
// the case table, so that other modules can count topology without a mesh.
#include <bit>

#include "mesh/detail/mc_table.h"
#include "mesh/mesh.h"

namespace holefill::mesh {

const std::array<std::int8_t, 256>& cube_euler_x4() {
  static const std::array<std::int8_t, 256> table = [] {
    std::array<std::int8_t, 256> t{};
    const auto& cases = detail::cube_cases();
    for (int m = 0; m < 256; ++m) {
      const detail::CubeCase& c = cases[m];
      // A vertex on a cube edge is shared by 4 cubes (1/4 each), centre
      // vertices and faces belong to this cube, and every mesh edge is seen
      // from two triangle sides (1/2 each), in this cube or across a cube
      // face in the neighbour: 4 chi = V + 4 C + 4 F - 2 * 3 F.
      t[m] = static_cast<std::int8_t>(std::popcount(c.edge_mask) + 4 * c.centre_count - 2 * c.tri_count);
    }
    return t;
  }();
  return table;
}

}  // namespace holefill::mesh
