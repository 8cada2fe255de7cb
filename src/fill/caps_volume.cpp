// Writing the shaped caps back into the filled volume (fill.h).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <unordered_map>
#include <vector>

#include "core/geometry.h"
#include "fill/caps_volume.h"
#include "fill/detail/caps_volume.h"
#include "mesh/mesh.h"

namespace holefill::fill {
namespace {

using volume::Element;
using volume::State;

using Point = std::array<double, 3>;  // voxel coordinates: voxel centres at integers

Point to_grid(const Vec3f& p, const volume::Volume& volume) {
  const auto origin = volume.origin_m();
  const double h = volume.voxel_size_m();
  return {(p.x - origin[0]) / h, (p.y - origin[1]) / h, (p.z - origin[2]) / h};
}

// The lines along x are moved off the grid by these fractions of a voxel in
// y and z, so that no line runs through a vertex or along an edge of the
// cut's mesh, whose vertices all lie on grid edges: a crossing is then
// counted once, and on the correct side.
constexpr double kLineOffsetY = 1.234567e-4, kLineOffsetZ = 2.718281e-4;

// Where the line (y, z) (offset as above) crosses triangle abc, by edge
// functions in the yz plane; those of a shared edge are exact negatives of
// each other, so a line crosses a closed surface's neighbouring triangles
// once in all. Returns the sign of the triangle's normal along x (+1: the
// line leaves the inside there) or 0 for no crossing, and the crossing's x.
int crossing(const Point& a, const Point& b, const Point& c, double y, double z, double& x) {
  const auto edge = [&](const Point& u, const Point& v) { return (u[1] - y) * (v[2] - z) - (u[2] - z) * (v[1] - y); };
  const double ea = edge(b, c), eb = edge(c, a), ec = edge(a, b);
  const bool positive = ea > 0 && eb > 0 && ec > 0, negative = ea < 0 && eb < 0 && ec < 0;
  if (!positive && !negative) return 0;
  const double sum = ea + eb + ec;
  x = (ea * a[0] + eb * b[0] + ec * c[0]) / sum;
  return positive ? 1 : -1;
}

// A voxel's distance is derived where it lies within the band; the
// margin round a cap's box holds the band and one voxel more, so that the
// voxels at the box's faces keep their side (the moved triangles are
// farther away).
int margin_voxels(float band_voxels) { return static_cast<int>(std::ceil(band_voxels)) + 1; }

// Voxel (x, y, z)'s place in box b held dense, x fastest.
std::size_t box_index(const Box& b, int x, int y, int z) {
  const auto nx = static_cast<std::size_t>(b.x1 - b.x0 + 1), ny = static_cast<std::size_t>(b.y1 - b.y0 + 1);
  return static_cast<std::size_t>(x - b.x0) +
         nx * (static_cast<std::size_t>(y - b.y0) + ny * static_cast<std::size_t>(z - b.z0));
}

// Four times the change of the marching-cubes mesh's Euler characteristic
// when box `b` of `volume` goes from `before` to `after` (box order, x
// fastest): the cells with a changed corner, read before and after; corners
// beyond the box are the volume's, and beyond the volume outside.
int euler_x4_change(const volume::Volume& volume, const Box& b, const std::vector<Element>& before,
                    const std::vector<Element>& after) {
  const int nx = b.x1 - b.x0 + 1, ny = b.y1 - b.y0 + 1, nz = b.z1 - b.z0 + 1;
  const Dims d = volume.dims();
  const auto index = [&](int x, int y, int z) { return box_index(b, x, y, z); };
  // Lines beyond the box, read when a cell needs one of their voxels.
  std::unordered_map<std::int64_t, std::vector<std::uint8_t>> beyond;
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  const auto inside = [&](int x, int y, int z, bool changed) -> bool {
    if (b.contains(x, y, z)) return volume::inside_when_filled((changed ? after : before)[index(x, y, z)]);
    if (x < 0 || y < 0 || z < 0 || x >= d.x || y >= d.y || z >= d.z) return false;
    const std::int64_t key = y + std::int64_t{d.y} * z;
    auto it = beyond.find(key);
    if (it == beyond.end()) {
      volume.read_line(y, z, line);
      std::vector<std::uint8_t> bits(line.size());
      for (std::size_t i = 0; i < line.size(); ++i) bits[i] = volume::inside_when_filled(line[i]);
      it = beyond.emplace(key, std::move(bits)).first;
    }
    return it->second[static_cast<std::size_t>(x)];
  };
  // Cells by their lowest corner, from (b.x0 - 1, ...) to (b.x1, ...).
  std::vector<std::uint8_t> done(static_cast<std::size_t>(nx + 1) * (ny + 1) * (nz + 1), 0);
  const auto& table = mesh::cube_euler_x4();
  int x4 = 0;
  for (int z = b.z0; z <= b.z1; ++z)
    for (int y = b.y0; y <= b.y1; ++y)
      for (int x = b.x0; x <= b.x1; ++x) {
        const std::size_t k = index(x, y, z);
        if (volume::inside_when_filled(before[k]) == volume::inside_when_filled(after[k])) continue;
        for (int c = 0; c < 8; ++c) {
          const int cx = x - (c & 1), cy = y - ((c >> 1) & 1), cz = z - ((c >> 2) & 1);
          const std::size_t cell =
              static_cast<std::size_t>(cx - b.x0 + 1) +
              static_cast<std::size_t>(nx + 1) *
                  (static_cast<std::size_t>(cy - b.y0 + 1) + static_cast<std::size_t>(ny + 1) * (cz - b.z0 + 1));
          if (done[cell]) continue;
          done[cell] = 1;
          int was = 0, now = 0;
          for (int corner = 0; corner < 8; ++corner) {
            const int qx = cx + (corner & 1), qy = cy + ((corner >> 1) & 1), qz = cz + ((corner >> 2) & 1);
            was |= inside(qx, qy, qz, false) << corner;
            now |= inside(qx, qy, qz, true) << corner;
          }
          x4 += table[static_cast<std::size_t>(now)] - table[static_cast<std::size_t>(was)];
        }
      }
  return x4;
}

using detail::Cap;
using detail::CapVoxels;
using detail::PaddedSides;

// InputError unless the two volumes share shape and frame, the cut
// positions match the mesh's vertices, the band is in [1, 4] and every
// triangle's vertices exist.
void check_inputs(const volume::Volume& filled, const Mesh& capped, std::span<const Vec3f> cut_positions,
                  const volume::Volume& before_cut, const CapsVolumeOptions& opts) {
  if (filled.dims() != before_cut.dims() || filled.voxel_size_m() != before_cut.voxel_size_m() ||
      filled.origin_m() != before_cut.origin_m())
    throw InputError("write_caps_to_volume: the volume before the cut has another shape or frame");
  if (cut_positions.size() != capped.positions.size())
    throw InputError("write_caps_to_volume: " + std::to_string(cut_positions.size()) + " cut positions for " +
                     std::to_string(capped.positions.size()) + " vertices");
  if (!(opts.band_voxels >= 1 && opts.band_voxels <= 4))
    throw InputError("write_caps_to_volume: band_voxels " + std::to_string(opts.band_voxels) + " not in [1, 4]");
  const std::size_t n = capped.positions.size();
  for (const auto& t : capped.triangles)
    for (const std::uint32_t v : t)
      if (v >= n) throw InputError("write_caps_to_volume: triangle vertex " + std::to_string(v) + " out of range");
}

// Caps that leave the grid (a sphere's top above the scans' box: the grid
// is not a bound, SmoothCapsOptions::grid_is_bound) grow it, by EMPTY
// voxels: outside, as the space beyond the border was to the cut and to
// extraction, so the volume means what it meant before. With grow_grid,
// `filled` is grown to hold every cap's box, the boxes move with it, and
// stats.grown says by how much; then every box is clipped to the grid and
// the caps left empty are dropped. Returns the voxels added before the
// grid along x, y and z (0 without growing).
std::array<int, 3> fit_grid_to_caps(volume::Volume& filled, std::vector<Cap>& caps, bool grow_grid,
                                    CapsVolumeStats& stats) {
  Dims d = filled.dims();
  std::array<int, 3> pad_low{0, 0, 0};
  if (grow_grid && !caps.empty()) {
    Box all = caps.front().box;
    for (const Cap& cap : caps)
      all = {std::min(all.x0, cap.box.x0), std::max(all.x1, cap.box.x1), std::min(all.y0, cap.box.y0),
             std::max(all.y1, cap.box.y1), std::min(all.z0, cap.box.z0), std::max(all.z1, cap.box.z1)};
    pad_low = {std::max(0, -all.x0), std::max(0, -all.y0), std::max(0, -all.z0)};
    const std::array<int, 3> pad_high{std::max(0, all.x1 - (d.x - 1)), std::max(0, all.y1 - (d.y - 1)),
                                      std::max(0, all.z1 - (d.z - 1))};
    stats.grown = {pad_low[0], pad_high[0], pad_low[1], pad_high[1], pad_low[2], pad_high[2]};
    if (std::any_of(stats.grown.begin(), stats.grown.end(), [](int p) { return p > 0; })) {
      filled = volume::grown_grid(filled, pad_low, pad_high);
      for (Cap& cap : caps)
        cap.box = {cap.box.x0 + pad_low[0], cap.box.x1 + pad_low[0], cap.box.y0 + pad_low[1],
                   cap.box.y1 + pad_low[1], cap.box.z0 + pad_low[2], cap.box.z1 + pad_low[2]};
      d = filled.dims();
    }
  }
  for (Cap& cap : caps) cap.box = intersect(cap.box, Box::of(d));
  std::erase_if(caps, [](const Cap& cap) { return cap.box.is_empty(); });
  return pad_low;
}

// The triangles near each cap (the shaped cap and the observed surface
// round it): every triangle of `capped` whose box in `frame`'s grid, grown
// by `band` voxels, meets the cap's box goes to its `nearby`, ascending,
// once. Found through a hash of coarse cells so that the cost is one pass
// over the mesh whatever the number of caps.
void find_nearby_triangles(const Mesh& capped, const volume::Volume& frame, double band, std::vector<Cap>& caps) {
  constexpr int kCell = 16;
  const auto cell_key = [](int cx, int cy, int cz) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(cx)) << 42) ^
           (static_cast<std::uint64_t>(static_cast<std::uint32_t>(cy)) << 21) ^ static_cast<std::uint32_t>(cz);
  };
  const auto cell_of = [](int v) { return v >= 0 ? v / kCell : -((-v + kCell - 1) / kCell); };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> caps_of_cell;
  for (std::uint32_t c = 0; c < caps.size(); ++c) {
    const Box& b = caps[c].box;
    for (int cz = cell_of(b.z0); cz <= cell_of(b.z1); ++cz)
      for (int cy = cell_of(b.y0); cy <= cell_of(b.y1); ++cy)
        for (int cx = cell_of(b.x0); cx <= cell_of(b.x1); ++cx) caps_of_cell[cell_key(cx, cy, cz)].push_back(c);
  }
  std::vector<std::uint32_t> last_added(caps.size(), UINT32_MAX);
  for (std::uint32_t f = 0; f < capped.triangles.size(); ++f) {
    std::array<double, 3> lo{}, hi{};
    for (int a = 0; a < 3; ++a) lo[a] = std::numeric_limits<double>::max(), hi[a] = -lo[a];
    for (const std::uint32_t v : capped.triangles[f]) {
      const Point g = to_grid(capped.positions[v], frame);
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], g[a] - band), hi[a] = std::max(hi[a], g[a] + band);
    }
    const int x0 = static_cast<int>(std::floor(lo[0])), x1 = static_cast<int>(std::ceil(hi[0]));
    const int y0 = static_cast<int>(std::floor(lo[1])), y1 = static_cast<int>(std::ceil(hi[1]));
    const int z0 = static_cast<int>(std::floor(lo[2])), z1 = static_cast<int>(std::ceil(hi[2]));
    for (int cz = cell_of(z0); cz <= cell_of(z1); ++cz)
      for (int cy = cell_of(y0); cy <= cell_of(y1); ++cy)
        for (int cx = cell_of(x0); cx <= cell_of(x1); ++cx) {
          const auto it = caps_of_cell.find(cell_key(cx, cy, cz));
          if (it == caps_of_cell.end()) continue;
          for (const std::uint32_t c : it->second) {
            const Box& b = caps[c].box;
            if (last_added[c] == f || x1 < b.x0 || x0 > b.x1 || y1 < b.y0 || y0 > b.y1 || z1 < b.z0 || z0 > b.z1)
              continue;
            last_added[c] = f;
            caps[c].nearby.push_back(f);
          }
        }
  }
}

// Per voxel of a cap's box that may change: the squared distance (voxels)
// to the nearest of the cap's nearby triangles within the band, and that
// triangle (UINT32_MAX and the largest float where none is).
struct NearestTriangles {
  std::vector<float> distance2;
  std::vector<std::uint32_t> nearest;
};

// Distances to the shaped surface within the band, triangle by triangle
// over the voxels of its grown box that may change (side_after not kKeeps);
// a later triangle replaces an earlier one only where it is strictly nearer.
NearestTriangles nearest_triangles(const CapVoxels& voxels, const Cap& cap, const Mesh& capped,
                                   const volume::Volume& frame, double band) {
  const Box& b = voxels.box;
  constexpr float kFar = std::numeric_limits<float>::max();
  NearestTriangles out{std::vector<float>(voxels.count(), kFar),
                       std::vector<std::uint32_t>(voxels.count(), UINT32_MAX)};
  for (const std::uint32_t f : cap.nearby) {
    const auto& t = capped.triangles[f];
    const Point p0 = to_grid(capped.positions[t[0]], frame), p1 = to_grid(capped.positions[t[1]], frame),
                p2 = to_grid(capped.positions[t[2]], frame);
    const auto lo = [&](int a) {
      return std::max(static_cast<int>(std::ceil(std::min({p0[a], p1[a], p2[a]}) - band)),
                      std::array{b.x0, b.y0, b.z0}[a]);
    };
    const auto hi = [&](int a) {
      return std::min(static_cast<int>(std::floor(std::max({p0[a], p1[a], p2[a]}) + band)),
                      std::array{b.x1, b.y1, b.z1}[a]);
    };
    for (int z = lo(2); z <= hi(2); ++z)
      for (int y = lo(1); y <= hi(1); ++y)
        for (int x = lo(0); x <= hi(0); ++x) {
          const auto k = voxels.index(x, y, z);
          if (voxels.side_after[k] == CapVoxels::kKeeps) continue;
          const double dist2 = squared_distance_to_triangle(Point{double(x), double(y), double(z)}, p0, p1, p2);
          if (dist2 < out.distance2[k]) out.distance2[k] = static_cast<float>(dist2), out.nearest[k] = f;
        }
  }
  return out;
}

// The new element of each voxel that may change: within the band, its
// signed distance to the nearest triangle (negative inside) as a derived
// SEEN voxel with that triangle's normal; beyond it, its side alone
// (UNSEEN inside, EMPTY outside), unless it already holds a SEEN element
// on that side.
void derive_elements(CapVoxels& voxels, const NearestTriangles& near, const Mesh& capped, double band) {
  for (std::size_t k = 0; k < voxels.count(); ++k) {
    if (voxels.side_after[k] == CapVoxels::kKeeps) continue;
    const bool inside = voxels.side_after[k] == 1;
    const Element& e = voxels.old_elements[k];
    if (near.distance2[k] < band * band) {
      const double dist = std::sqrt(static_cast<double>(near.distance2[k]));
      const auto& t = capped.triangles[near.nearest[k]];
      const Vec3f normal = normalized(
          cross(capped.positions[t[1]] - capped.positions[t[0]], capped.positions[t[2]] - capped.positions[t[0]]));
      Element next = Element::seen(static_cast<float>(inside ? -dist : dist), 0.0f, normal);
      // Extraction's side is the sign (inside below 0): a distance that
      // rounds to 0 must not move an inside voxel out.
      if (inside && next.distance_q >= 0) next.distance_q = -1;
      voxels.new_elements[k] = next;
    } else if (e.state != State::kSeen || volume::inside_when_filled(e) != inside) {
      // (A derived distance beyond the band on its side, an earlier
      // fill's such as ops::diffuse, is kept.)
      voxels.new_elements[k] = inside ? Element::unseen() : Element::empty();
    }
  }
}

// Padded voxel p back to its old element and side.
void revert(PaddedSides& sides, CapVoxels& voxels, std::size_t p) {
  const std::size_t k = sides.unpadded(p);
  voxels.new_elements[k] = voxels.old_elements[k];
  sides.side[p] = volume::inside_when_filled(voxels.old_elements[k]) ? PaddedSides::kInside : PaddedSides::kOutside;
}

// Nor a new handle: with the pieces and cavities as they were, the
// genus changes by minus half the change of the mesh's Euler
// characteristic, which the marching-cubes cells around the changed
// voxels give (mesh::cube_euler_x4). A cap that would lower it goes
// back to the cut's labels whole (new_elements = old_elements, counted in
// stats.caps_kept_flat).
void keep_flat_if_new_handle(const volume::Volume& filled, CapVoxels& voxels, CapsVolumeStats& stats) {
  if (euler_x4_change(filled, voxels.box, voxels.old_elements, voxels.new_elements) < 0) {
    voxels.new_elements = voxels.old_elements;
    ++stats.caps_kept_flat;
  }
}

// The new elements into `filled`, line by line (only the lines where one
// differs from the old), counting the side changes and derived voxels.
void write_cap_voxels(volume::Volume& filled, const CapVoxels& voxels, CapsVolumeStats& stats) {
  const Box& b = voxels.box;
  std::vector<Element> line(static_cast<std::size_t>(filled.dims().x));
  for (int z = b.z0; z <= b.z1; ++z)
    for (int y = b.y0; y <= b.y1; ++y) {
      bool changed = false;
      for (int x = b.x0; x <= b.x1; ++x) {
        const auto k = voxels.index(x, y, z);
        const Element& e = voxels.old_elements[k];
        const Element& next = voxels.new_elements[k];
        if (next == e) continue;
        if (!changed) filled.read_line(y, z, line);
        changed = true;
        if (volume::inside_when_filled(e) != volume::inside_when_filled(next))
          ++(volume::inside_when_filled(next) ? stats.made_inside : stats.made_outside);
        if (next.state == State::kSeen) ++stats.derived_voxels;
        line[static_cast<std::size_t>(x)] = next;
      }
      if (changed) filled.write_line(y, z, line);
    }
}

// Everything in the block of the volume for one cap (its box within the
// grid), from the change of side to the write. A later cap reads what an
// earlier one wrote.
void write_cap(volume::Volume& filled, const Cap& cap, const Mesh& capped, std::span<const Vec3f> cut_positions,
               const volume::Volume& before_cut, std::array<int, 3> pad_low, double band, CapsVolumeStats& stats) {
  const std::vector<std::int8_t> change = detail::side_change(cap, capped, cut_positions, filled);
  CapVoxels voxels = detail::read_fill_voxels(filled, before_cut, pad_low, cap.box, change, stats);
  derive_elements(voxels, nearest_triangles(voxels, cap, capped, filled, band), capped, band);
  PaddedSides sides = detail::padded_sides(voxels);
  detail::revert_new_pieces(sides, voxels, stats);
  detail::revert_cut_off_parts(sides, voxels, stats);
  keep_flat_if_new_handle(filled, voxels, stats);
  write_cap_voxels(filled, voxels, stats);
}

}  // namespace

namespace detail {

std::size_t CapVoxels::index(int x, int y, int z) const { return box_index(box, x, y, z); }

// A cap's border edges join unmoved vertices only, so the cap as cut and
// the cap as shaped share their border: together (one reversed) they
// close, and the space between them is what changes side.
std::vector<Cap> find_caps(const Mesh& capped, std::span<const Vec3f> cut_positions, const volume::Volume& frame,
                           int margin) {
  const std::size_t n = capped.positions.size();
  std::vector<std::uint8_t> moved(n, 0);
  for (std::size_t v = 0; v < n; ++v) moved[v] = capped.positions[v] != cut_positions[v];
  DisjointSets sets(n);
  std::vector<std::uint32_t> moving;
  for (std::uint32_t f = 0; f < capped.triangles.size(); ++f) {
    const auto& t = capped.triangles[f];
    std::uint32_t first = UINT32_MAX;
    for (const std::uint32_t v : t)
      if (moved[v]) {
        if (first == UINT32_MAX) first = v;
        sets.unite(first, v);
      }
    if (first != UINT32_MAX) moving.push_back(f);
  }
  std::unordered_map<std::uint32_t, std::size_t> cap_of_root;
  std::vector<Cap> caps;
  constexpr int kHuge = std::numeric_limits<int>::max();
  for (const std::uint32_t f : moving) {
    const auto& t = capped.triangles[f];
    std::uint32_t root = UINT32_MAX;
    for (const std::uint32_t v : t)
      if (moved[v]) root = sets.find(v);
    const auto [it, is_new] = cap_of_root.try_emplace(root, caps.size());
    if (is_new) caps.push_back({{}, {kHuge, -kHuge, kHuge, -kHuge, kHuge, -kHuge}, {}});
    Cap& cap = caps[it->second];
    cap.triangles.push_back(f);
    for (const std::uint32_t v : t)
      for (const Vec3f& p : {capped.positions[v], cut_positions[v]}) {
        const Point g = to_grid(p, frame);
        cap.box.x0 = std::min(cap.box.x0, static_cast<int>(std::floor(g[0])) - margin);
        cap.box.x1 = std::max(cap.box.x1, static_cast<int>(std::ceil(g[0])) + margin);
        cap.box.y0 = std::min(cap.box.y0, static_cast<int>(std::floor(g[1])) - margin);
        cap.box.y1 = std::max(cap.box.y1, static_cast<int>(std::ceil(g[1])) + margin);
        cap.box.z0 = std::min(cap.box.z0, static_cast<int>(std::floor(g[2])) - margin);
        cap.box.z1 = std::max(cap.box.z1, static_cast<int>(std::ceil(g[2])) + margin);
      }
  }
  return caps;
}

// Along each line, the crossings of the shaped cap count +-1 and those of
// the cut's cap the opposite. Their sum from -infinity is the difference
// of the two caps' winding numbers, which is the change of the closed
// mesh's inside, since the rest of the mesh is common to both.
// Each triangle adds its crossing to the lines its yz extent covers;
// crossings before the box count at its first voxel.
std::vector<std::int8_t> side_change(const Cap& cap, const Mesh& capped, std::span<const Vec3f> cut_positions,
                                     const volume::Volume& frame) {
  const Box& b = cap.box;
  const int nx = b.x1 - b.x0 + 1, ny = b.y1 - b.y0 + 1, nz = b.z1 - b.z0 + 1;
  const auto index = [&](int x, int y, int z) { return box_index(b, x, y, z); };
  const std::size_t count = static_cast<std::size_t>(nx) * ny * nz;
  std::vector<std::int8_t> change(count, 0);
  const auto stride = static_cast<std::size_t>(nx) + 1;
  std::vector<std::int32_t> steps(stride * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz), 0);
  for (const std::uint32_t f : cap.triangles) {
    const auto& t = capped.triangles[f];
    for (int version = 0; version < 2; ++version) {
      const Point p0 = to_grid(version == 0 ? capped.positions[t[0]] : cut_positions[t[0]], frame);
      const Point p1 = to_grid(version == 0 ? capped.positions[t[1]] : cut_positions[t[1]], frame);
      const Point p2 = to_grid(version == 0 ? capped.positions[t[2]] : cut_positions[t[2]], frame);
      const int y0 = std::max(b.y0, static_cast<int>(std::ceil(std::min({p0[1], p1[1], p2[1]}) - kLineOffsetY)));
      const int y1 = std::min(b.y1, static_cast<int>(std::floor(std::max({p0[1], p1[1], p2[1]}) - kLineOffsetY)));
      const int z0 = std::max(b.z0, static_cast<int>(std::ceil(std::min({p0[2], p1[2], p2[2]}) - kLineOffsetZ)));
      const int z1 = std::min(b.z1, static_cast<int>(std::floor(std::max({p0[2], p1[2], p2[2]}) - kLineOffsetZ)));
      for (int z = z0; z <= z1; ++z)
        for (int y = y0; y <= y1; ++y) {
          double x = 0;
          const int sign = crossing(p0, p1, p2, y + kLineOffsetY, z + kLineOffsetZ, x);
          if (sign == 0) continue;
          const double first = std::ceil(x);  // voxels beyond the crossing
          const int k = first <= b.x0 ? 0 : first > b.x1 ? nx : static_cast<int>(first) - b.x0;
          const std::size_t line_at = stride * (static_cast<std::size_t>(y - b.y0) +
                                                static_cast<std::size_t>(ny) * static_cast<std::size_t>(z - b.z0));
          // Leaving the shaped mesh's inside lowers it; the cut's cap counts reversed.
          steps[line_at + static_cast<std::size_t>(k)] += version == 0 ? -sign : sign;
        }
    }
  }
  for (int z = b.z0; z <= b.z1; ++z)
    for (int y = b.y0; y <= b.y1; ++y) {
      const std::size_t line_at = stride * (static_cast<std::size_t>(y - b.y0) +
                                            static_cast<std::size_t>(ny) * static_cast<std::size_t>(z - b.z0));
      int sum = 0;
      for (int k = 0; k < nx; ++k) {
        sum += steps[line_at + static_cast<std::size_t>(k)];
        change[index(b.x0 + k, y, z)] = static_cast<std::int8_t>(std::clamp(sum, -2, 2));
      }
    }
  return change;
}

// Only voxels the fill decided change: those UNSEEN before the cut and
// derived ones (SEEN of weight 0). Observed SEEN voxels and carved ones
// are the evidence, and keep their values whatever the caps say (no
// distance is needed there).
CapVoxels read_fill_voxels(const volume::Volume& filled, const volume::Volume& before_cut, std::array<int, 3> pad_low,
                           const Box& box, std::span<const std::int8_t> change, CapsVolumeStats& stats) {
  CapVoxels voxels;
  voxels.box = box;
  const Box& b = voxels.box;
  const std::size_t count = voxels.count();
  voxels.old_elements.resize(count);
  voxels.new_elements.resize(count);
  voxels.side_after.assign(count, CapVoxels::kKeeps);
  const Dims d = filled.dims();
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  std::vector<State> was(static_cast<std::size_t>(d.x));
  for (int z = b.z0; z <= b.z1; ++z)
    for (int y = b.y0; y <= b.y1; ++y) {
      filled.read_line(y, z, line);
      // Voxels of the grown part were never observed: UNSEEN before the cut.
      const int old_y = y - pad_low[1], old_z = z - pad_low[2];
      const Dims old_d = before_cut.dims();
      std::fill(was.begin(), was.end(), State::kUnseen);
      if (old_y >= 0 && old_z >= 0 && old_y < old_d.y && old_z < old_d.z)
        before_cut.encoded_line(old_y, old_z)
            .decode_states(std::span(was).subspan(static_cast<std::size_t>(pad_low[0])));
      for (int x = b.x0; x <= b.x1; ++x) {
        const Element& e = line[static_cast<std::size_t>(x)];
        const auto k = voxels.index(x, y, z);
        voxels.old_elements[k] = voxels.new_elements[k] = e;
        const bool is_fill =
            was[static_cast<std::size_t>(x)] == State::kUnseen || (e.state == State::kSeen && e.weight_q == 0);
        if (!is_fill) continue;
        const int inside = (volume::inside_when_filled(e) ? 1 : 0) + change[k];
        if (inside < 0 || inside > 1) {
          ++stats.inconsistent_voxels;  // the caps cross each other or the mesh: keep the cut's side
          continue;
        }
        voxels.side_after[k] = static_cast<std::uint8_t>(inside);
      }
    }
  return voxels;
}

std::size_t PaddedSides::padded(std::size_t k) const {
  const std::size_t x = k % static_cast<std::size_t>(nx), y = k / static_cast<std::size_t>(nx) % ny,
                    z = k / (static_cast<std::size_t>(nx) * ny);
  return (x + 1) + static_cast<std::size_t>(px) * ((y + 1) + static_cast<std::size_t>(py) * (z + 1));
}

std::size_t PaddedSides::unpadded(std::size_t p) const {
  const std::size_t x = p % static_cast<std::size_t>(px) - 1, y = p / static_cast<std::size_t>(px) % py - 1,
                    z = p / (static_cast<std::size_t>(px) * py) - 1;
  return x + static_cast<std::size_t>(nx) * (y + static_cast<std::size_t>(ny) * z);
}

std::span<const std::ptrdiff_t> PaddedSides::neighbours(bool inside) const {
  return std::span<const std::ptrdiff_t>(offsets.data(), static_cast<std::size_t>(inside ? face_count : 26));
}

PaddedSides padded_sides(const CapVoxels& voxels) {
  PaddedSides sides;
  const int nz = voxels.nz();
  sides.nx = voxels.nx();
  sides.ny = voxels.ny();
  sides.px = sides.nx + 2;
  sides.py = sides.ny + 2;
  const int px = sides.px, py = sides.py;
  const std::size_t padded_count = static_cast<std::size_t>(px) * py * (nz + 2);
  sides.side.assign(padded_count, PaddedSides::kBeyondBox);
  sides.flipped.assign(padded_count, 0);
  for (std::size_t k = 0; k < voxels.count(); ++k) {
    const std::size_t p = sides.padded(k);
    sides.side[p] = volume::inside_when_filled(voxels.new_elements[k]) ? PaddedSides::kInside : PaddedSides::kOutside;
    sides.flipped[p] = volume::inside_when_filled(voxels.old_elements[k]) != static_cast<bool>(sides.side[p]);
  }
  int all_count = 0;
  for (int pass = 0; pass < 2; ++pass)
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int steps_away = std::abs(dx) + std::abs(dy) + std::abs(dz);
          if (steps_away == 0 || (pass == 0) != (steps_away == 1)) continue;
          sides.offsets[static_cast<std::size_t>(all_count++)] =
              dx + std::ptrdiff_t{px} * (dy + std::ptrdiff_t{py} * dz);
          if (pass == 0) ++sides.face_count;
        }
  return sides;
}

// Where two sheets of a faired cap come within a voxel of each other, or
// of the observed surface, the band's signs can otherwise leave a speck
// (docs/evidence/caps-volume.md). Inside is 6-connected and outside
// 26-connected, as marching cubes separates them.
void revert_new_pieces(PaddedSides& sides, CapVoxels& voxels, CapsVolumeStats& stats) {
  const auto& side = sides.side;
  const auto& flipped = sides.flipped;
  std::vector<std::uint8_t> seen_flip(side.size(), 0);
  std::vector<std::size_t> component, queue;
  for (std::size_t start_k = 0; start_k < voxels.count(); ++start_k) {
    const std::size_t start = sides.padded(start_k);
    if (!flipped[start] || seen_flip[start]) continue;
    const std::uint8_t made = side[start];
    component.clear();
    queue.assign(1, start);
    seen_flip[start] = 1;
    bool anchored = false;
    while (!queue.empty()) {
      const std::size_t p = queue.back();
      queue.pop_back();
      component.push_back(p);
      for (const std::ptrdiff_t o : sides.neighbours(made == PaddedSides::kInside)) {
        const std::size_t q = p + static_cast<std::size_t>(o);
        if (side[q] == PaddedSides::kBeyondBox || (side[q] == made && !flipped[q])) {
          anchored = true;
        } else if (side[q] == made && !seen_flip[q]) {
          seen_flip[q] = 1;
          queue.push_back(q);
        }
      }
    }
    if (anchored) continue;
    for (const std::size_t p : component) revert(sides, voxels, p);
    stats.reverted_voxels += static_cast<std::int64_t>(component.size());
  }
}

// A part that holds an unchanged voxel (the observed or carved voxel a
// moved cap passed by) and meets a changed voxel was joined to the rest
// through that one before.
// Only a part that meets a changed voxel can hold one to put back, so
// the parts are grown from the other-side neighbours of changed voxels
// (as each side connects: inside through faces, outside through all
// 26), and a part is given up as soon as it reaches the box's faces or
// a voxel of a part given up before (it is then the same part).
void revert_cut_off_parts(PaddedSides& sides, CapVoxels& voxels, CapsVolumeStats& stats) {
  const auto& side = sides.side;
  auto& flipped = sides.flipped;
  const int px = sides.px, py = sides.py;
  std::vector<std::size_t> component, queue, changed_neighbours, seeds;
  for (int round = 0; round < 8; ++round) {
    std::vector<std::uint8_t> labelled(side.size(), 0);
    std::vector<std::size_t> to_revert;
    seeds.clear();
    for (std::size_t k = 0; k < voxels.count(); ++k) {
      const std::size_t q = sides.padded(k);
      if (!flipped[q]) continue;
      for (const std::ptrdiff_t o : sides.neighbours(false)) {
        const std::size_t p = q + static_cast<std::size_t>(o);
        if (side[p] == PaddedSides::kBeyondBox || side[p] == side[q]) continue;
        const bool face = std::abs(o) == 1 || std::abs(o) == px || std::abs(o) == std::ptrdiff_t{px} * py;
        if (side[p] == PaddedSides::kOutside || face) seeds.push_back(p);
      }
    }
    for (const std::size_t start : seeds) {
      if (labelled[start]) continue;
      const std::uint8_t part = side[start];
      component.clear();
      queue.assign(1, start);
      labelled[start] = 1;
      bool given_up = false, holds_unchanged = false;
      changed_neighbours.clear();
      while (!queue.empty() && !given_up) {
        const std::size_t p = queue.back();
        queue.pop_back();
        component.push_back(p);
        holds_unchanged |= !flipped[p];
        for (const std::ptrdiff_t o : sides.neighbours(part == PaddedSides::kInside)) {
          const std::size_t q = p + static_cast<std::size_t>(o);
          if (side[q] == PaddedSides::kBeyondBox) {
            given_up = true;
          } else if (side[q] != part) {
            if (flipped[q]) changed_neighbours.push_back(q);
          } else if (labelled[q] == 2) {
            given_up = true;
          } else if (!labelled[q]) {
            labelled[q] = 1;
            queue.push_back(q);
          }
        }
      }
      if (given_up) {
        // Reaches the faces: mark what was reached, and what waits in the
        // queue, as such, so that no later seed grows it again.
        for (const std::size_t p : component) labelled[p] = 2;
        for (const std::size_t p : queue) labelled[p] = 2;
        continue;
      }
      if (holds_unchanged) to_revert.insert(to_revert.end(), changed_neighbours.begin(), changed_neighbours.end());
    }
    if (to_revert.empty()) break;
    for (const std::size_t p : to_revert) {
      if (!flipped[p]) continue;
      revert(sides, voxels, p);
      flipped[p] = 0;
      ++stats.reverted_voxels;
    }
  }
}

}  // namespace detail

// The phases, in order: the caps, the grid grown to hold them, the
// triangles near each, then each cap written in turn (side_change,
// read_fill_voxels, the band's distances, the searches that put back new
// pieces, cut-off parts and handles, the write). One cap after the other:
// a later cap reads what an earlier one wrote, and its distances see the
// earlier cap's shaped triangles, so caps whose boxes overlap agree.
CapsVolumeStats write_caps_to_volume(volume::Volume& filled, const Mesh& capped, std::span<const Vec3f> cut_positions,
                                     const volume::Volume& before_cut, const CapsVolumeOptions& opts) {
  check_inputs(filled, capped, cut_positions, before_cut, opts);
  CapsVolumeStats stats;
  std::vector<Cap> caps = detail::find_caps(capped, cut_positions, filled, margin_voxels(opts.band_voxels));
  const std::array<int, 3> pad_low = fit_grid_to_caps(filled, caps, opts.grow_grid, stats);
  stats.caps = caps.size();
  if (caps.empty()) return stats;
  const double band = opts.band_voxels;
  find_nearby_triangles(capped, filled, band, caps);
  for (const Cap& cap : caps) write_cap(filled, cap, capped, cut_positions, before_cut, pad_low, band, stats);
  return stats;
}

}  // namespace holefill::fill
