// find_holes: the connected parts of the surface a fill made (fill.h).
#include <algorithm>
#include <array>
#include <span>
#include <vector>

#include "fill/holes.h"

namespace holefill::fill {
namespace {

using volume::State;

// What a voxel is to the fill's surface: inside or outside of it (UNSEEN
// or EMPTY, or a derived distance, SEEN of weight 0, by its sign: the shaped
// caps of a kept volume and diffusion write those), or observed.
enum class Side : std::uint8_t { kInside, kOutside, kObserved };

// The sides of slice z (x fastest, then y), or all outside beyond the grid:
// the space past the border counts as outside, as it does for the cut.
void read_slice(const volume::Volume& v, int z, std::vector<Side>& out, std::vector<volume::Element>& line) {
  const Dims d = v.dims();
  out.assign(static_cast<std::size_t>(d.x) * d.y, Side::kOutside);
  if (z < 0 || z >= d.z) return;
  line.resize(static_cast<std::size_t>(d.x));
  for (int y = 0; y < d.y; ++y) {
    v.read_line(y, z, line);
    Side* row = out.data() + static_cast<std::size_t>(y) * d.x;
    for (int x = 0; x < d.x; ++x) {
      const volume::Element& e = line[static_cast<std::size_t>(x)];
      const bool observed = e.state == State::kSeen && e.weight_q > 0;
      row[x] = observed ? Side::kObserved : volume::inside_when_filled(e) ? Side::kInside : Side::kOutside;
    }
  }
}

// A surface voxel: where it is, its UNSEEN-EMPTY faces, and whether it
// touches SEEN.
struct SurfaceVoxel {
  std::array<int, 3> at;
  std::uint8_t faces;
  bool rim;
};

// What a hole sums over its voxels.
struct Totals {
  std::array<int, 3> lo, hi;
  std::array<double, 3> sum{};
  std::int64_t voxels = 0, faces = 0, rim = 0;
};

}  // namespace

std::vector<Hole> find_holes(const volume::Volume& filled) {
  const Dims d = filled.dims();
  const std::size_t plane = static_cast<std::size_t>(d.x) * d.y;
  // Rolling window of states (z - 1, z, z + 1) and of node labels (z - 1, z).
  std::array<std::vector<Side>, 3> states;
  std::vector<volume::Element> line;
  read_slice(filled, -1, states[0], line);
  read_slice(filled, 0, states[1], line);
  constexpr std::uint32_t kNone = ~std::uint32_t{0};
  std::vector<std::uint32_t> labels_below(plane, kNone), labels(plane, kNone);
  DisjointSets sets;
  std::vector<SurfaceVoxel> voxels;
  for (int z = 0; z < d.z; ++z) {
    read_slice(filled, z + 1, states[2], line);
    std::fill(labels.begin(), labels.end(), kNone);
    const auto state = [&](int dz, int x, int y) {
      if (x < 0 || y < 0 || x >= d.x || y >= d.y) return Side::kOutside;
      return states[1 + dz][static_cast<std::size_t>(y) * d.x + x];
    };
    for (int y = 0; y < d.y; ++y)
      for (int x = 0; x < d.x; ++x) {
        if (state(0, x, y) != Side::kInside) continue;
        const int faces = (state(0, x - 1, y) == Side::kOutside) + (state(0, x + 1, y) == Side::kOutside) +
                          (state(0, x, y - 1) == Side::kOutside) + (state(0, x, y + 1) == Side::kOutside) +
                          (state(-1, x, y) == Side::kOutside) + (state(1, x, y) == Side::kOutside);
        if (faces == 0) continue;
        bool rim = false;
        for (int dz = -1; dz <= 1 && !rim; ++dz)
          for (int dy = -1; dy <= 1 && !rim; ++dy)
            for (int dx = -1; dx <= 1 && !rim; ++dx) rim = state(dz, x + dx, y + dy) == Side::kObserved;
        const std::uint32_t id = sets.add();
        voxels.push_back({{x, y, z}, static_cast<std::uint8_t>(faces), rim});
        const std::size_t at = static_cast<std::size_t>(y) * d.x + x;
        labels[at] = id;
        // The 26-neighbours already labelled: four in this slice, nine below.
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = x + dx, ny = y + dy;
            if (nx < 0 || ny < 0 || nx >= d.x || ny >= d.y) continue;
            const std::size_t n = static_cast<std::size_t>(ny) * d.x + nx;
            if (labels_below[n] != kNone) sets.unite(id, labels_below[n]);
            if ((dy < 0 || (dy == 0 && dx < 0)) && labels[n] != kNone) sets.unite(id, labels[n]);
          }
      }
    std::swap(labels_below, labels);
    std::rotate(states.begin(), states.begin() + 1, states.end());
  }

  // Totals per component, in the order of their roots (the smallest id),
  // each summed in id order: deterministic.
  constexpr std::uint32_t kNoSlot = ~std::uint32_t{0};
  std::vector<std::uint32_t> slot(voxels.size(), kNoSlot);
  std::vector<Totals> totals;
  for (std::uint32_t i = 0; i < voxels.size(); ++i) {
    const std::uint32_t r = sets.find(i);
    const SurfaceVoxel& v = voxels[i];
    if (slot[r] == kNoSlot) {
      slot[r] = static_cast<std::uint32_t>(totals.size());
      totals.push_back({v.at, v.at});
    }
    Totals& t = totals[slot[r]];
    for (int a = 0; a < 3; ++a) {
      t.lo[a] = std::min(t.lo[a], v.at[a]);
      t.hi[a] = std::max(t.hi[a], v.at[a]);
      t.sum[a] += v.at[a];
    }
    ++t.voxels;
    t.faces += v.faces;
    t.rim += v.rim;
  }
  const double h = filled.voxel_size_m();
  const std::array<double, 3> origin = filled.origin_m();
  const auto world = [&](double i, int a) { return static_cast<float>(origin[a] + h * i); };
  std::vector<Hole> holes;
  for (const Totals& n : totals) {
    Hole hole;
    hole.box = {n.lo[0], n.hi[0], n.lo[1], n.hi[1], n.lo[2], n.hi[2]};
    for (int a = 0; a < 3; ++a) {
      hole.box_m[0][a] = world(n.lo[a], a);
      hole.box_m[1][a] = world(n.hi[a], a);
      hole.center_m[a] = world(n.sum[a] / static_cast<double>(n.voxels), a);
    }
    hole.voxels = n.voxels;
    hole.faces = n.faces;
    hole.area_m2 = static_cast<double>(n.faces) * h * h;
    hole.rim_voxels = n.rim;
    holes.push_back(hole);
  }
  std::stable_sort(holes.begin(), holes.end(), [](const Hole& a, const Hole& b) { return a.faces > b.faces; });
  for (std::size_t k = 0; k < holes.size(); ++k) holes[k].id = static_cast<int>(k);
  return holes;
}

}  // namespace holefill::fill
