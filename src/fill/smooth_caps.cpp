// Shaping the caps the cut made (fill.h).
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "fill/fill.h"

namespace holefill::fill {
namespace {

using volume::State;

constexpr std::uint8_t kOutsideGrid = 255;
constexpr std::uint8_t kDerived = 254;  // SEEN of weight 0: a derived distance, not observed

// The states of a batch of voxels, each line they touch decoded once;
// voxels outside the grid give kOutsideGrid.
class StateBatch {
 public:
  // derived_apart: SEEN voxels of weight 0 (derived distances, volume.h)
  // are answered as kDerived instead of SEEN.
  explicit StateBatch(const volume::Volume& volume, bool derived_apart = false)
      : volume_(volume), derived_apart_(derived_apart) {}

  // Adds a query; returns its index into the answer.
  std::size_t ask(int x, int y, int z) {
    const Dims d = volume_.dims();
    const bool inside = x >= 0 && y >= 0 && z >= 0 && x < d.x && y < d.y && z < d.z;
    const std::int64_t line = inside ? std::int64_t{y} + std::int64_t{d.y} * z : -1;
    queries_.push_back({line, inside ? x : 0, static_cast<std::uint32_t>(queries_.size())});
    return queries_.size() - 1;
  }

  std::vector<std::uint8_t> answer() {
    std::vector<std::uint8_t> states(queries_.size(), kOutsideGrid);
    tbb::parallel_sort(queries_.begin(), queries_.end(),
                       [](const Query& a, const Query& b) { return a.line < b.line; });
    const Dims d = volume_.dims();
    std::vector<State> decoded(static_cast<std::size_t>(d.x));
    std::vector<volume::Element> elements(derived_apart_ ? static_cast<std::size_t>(d.x) : 0);
    std::int64_t current = -1;
    for (const Query& q : queries_) {
      if (q.line < 0) continue;
      if (q.line != current) {
        current = q.line;
        const volume::EncodedLine& line =
            volume_.encoded_line(static_cast<int>(q.line % d.y), static_cast<int>(q.line / d.y));
        if (derived_apart_) {
          line.decode(elements);
          for (std::size_t x = 0; x < elements.size(); ++x) decoded[x] = elements[x].state;
        } else {
          line.decode_states(decoded);
        }
      }
      const auto x = static_cast<std::size_t>(q.x);
      states[q.index] = derived_apart_ && decoded[x] == State::kSeen && elements[x].weight_q == 0
                            ? kDerived
                            : static_cast<std::uint8_t>(decoded[x]);
    }
    queries_.clear();
    return states;
  }

 private:
  struct Query {
    std::int64_t line;
    int x;
    std::uint32_t index;
  };
  const volume::Volume& volume_;
  bool derived_apart_;
  std::vector<Query> queries_;
};

// A vertex position in voxel coordinates (voxel centres at integers).
std::array<double, 3> grid_coordinates(const Vec3f& p, const volume::Volume& volume) {
  const auto origin = volume.origin_m();
  const double h = volume.voxel_size_m();
  return {(p.x - origin[0]) / h, (p.y - origin[1]) / h, (p.z - origin[2]) / h};
}

// Vertices that stay where marching cubes put them: those on a grid edge
// between two SEEN voxels of weight > 0 (the observed surface; a derived
// distance, ops::diffuse's, is a fill like any other), and those on an edge to
// outside the grid (where the grid's border closed the surface: the edge of
// a box the user chose, not a hole). A vertex lies on one grid edge: along
// one axis between two voxel centres, on integer coordinates along the
// others. One that marching cubes held mesh::kMinCrossingFraction off an
// end (its crossing was that close to the voxel centre there, or on it,
// where the sample was 0) was placed by that voxel's sample alone, so only
// that voxel is asked, as when such a vertex sat on the centre itself.
std::vector<std::uint8_t> observed_vertices(const Mesh& mesh, const volume::Volume& filled) {
  constexpr double kRounding = 1e-3;  // fractions below this are rounding of a grid coordinate
  constexpr double kAtEnd = mesh::kMinCrossingFraction + kRounding;
  StateBatch batch(filled, true);
  for (const Vec3f& p : mesh.positions) {
    const auto g = grid_coordinates(p, filled);
    int axis = -1;
    double largest = kRounding;
    for (int a = 0; a < 3; ++a) {
      const double f = std::abs(g[a] - std::round(g[a]));
      if (f > largest) largest = f, axis = a;
    }
    std::array<int, 3> lo{};
    for (int a = 0; a < 3; ++a) lo[a] = static_cast<int>(a == axis ? std::floor(g[a]) : std::round(g[a]));
    std::array<int, 3> hi = lo;
    if (axis >= 0) {
      const double f = g[axis] - lo[axis];
      if (f > 1 - kAtEnd) {
        hi[axis] = ++lo[axis];
      } else if (f >= kAtEnd) {
        hi[axis] = lo[axis] + 1;
      }
    }
    batch.ask(lo[0], lo[1], lo[2]);
    batch.ask(hi[0], hi[1], hi[2]);
  }
  const std::vector<std::uint8_t> states = batch.answer();
  std::vector<std::uint8_t> observed(mesh.positions.size());
  const auto seen = static_cast<std::uint8_t>(State::kSeen);
  for (std::size_t v = 0; v < observed.size(); ++v)
    observed[v] = (states[2 * v] == seen && states[2 * v + 1] == seen) || states[2 * v] == kOutsideGrid ||
                  states[2 * v + 1] == kOutsideGrid;
  return observed;
}

// Which of `vertices` lie inside carved space: their nearest voxel and its
// six face neighbours were all carved EMPTY, so the vertex is more than
// half a voxel into it (the carving's own resolution: a faired cap may
// round off a step of the carved boundary, not cross it); or, if the grid
// is a bound, their nearest voxel is outside it.
std::vector<std::uint8_t> in_carved_space(const Mesh& mesh, std::span<const std::uint32_t> vertices,
                                          const volume::Volume& filled, const volume::Volume& before_cut,
                                          bool grid_is_bound) {
  constexpr int kProbes = 7;
  constexpr int kOffsets[kProbes][3] = {{0, 0, 0}, {-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
  StateBatch now(filled), before(before_cut);
  for (const std::uint32_t v : vertices) {
    const auto g = grid_coordinates(mesh.positions[v], filled);
    const int x = static_cast<int>(std::lround(g[0])), y = static_cast<int>(std::lround(g[1])),
              z = static_cast<int>(std::lround(g[2]));
    for (const auto& o : kOffsets) {
      now.ask(x + o[0], y + o[1], z + o[2]);
      before.ask(x + o[0], y + o[1], z + o[2]);
    }
  }
  const std::vector<std::uint8_t> states = now.answer(), earlier = before.answer();
  std::vector<std::uint8_t> carved(vertices.size(), 1);
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (states[kProbes * i] == kOutsideGrid) {
      carved[i] = grid_is_bound;
      continue;
    }
    for (std::size_t c = kProbes * i; c < kProbes * (i + 1); ++c)
      if (states[c] != static_cast<std::uint8_t>(State::kEmpty) ||
          earlier[c] == static_cast<std::uint8_t>(State::kUnseen))
        carved[i] = 0;
  }
  return carved;
}

// A vertex that entered carved space goes back to where the cut put it,
// and the cap's displacement is blended down to it over this many rings,
// so that no dent is left; further rounds catch what the blend moves in
// (each holds more vertices, so it ends; the dragon needs 5).
constexpr int kBlendRings = 4;
constexpr int kBlendRounds = 16;

}  // namespace

SmoothCapsStats smooth_caps(Mesh& mesh, const volume::Volume& filled, const volume::Volume& before_cut,
                            const SmoothCapsOptions& opts) {
  if (filled.dims() != before_cut.dims() || filled.voxel_size_m() != before_cut.voxel_size_m() ||
      filled.origin_m() != before_cut.origin_m())
    throw InputError("smooth_caps: the volume before the cut has another shape or frame");
  const auto report = [&](double fraction) {
    if (opts.progress) opts.progress("caps", fraction);
  };
  report(0);
  const std::size_t n = mesh.positions.size();
  const std::vector<std::uint8_t> observed = observed_vertices(mesh, filled);
  std::vector<std::uint8_t> free(n);
  for (std::size_t v = 0; v < n; ++v) free[v] = !observed[v];
  report(0.2);

  const mesh::FairResult faired =
      mesh::fair_vertices(mesh, free, {.continuity = opts.continuity, .threads = opts.threads});
  SmoothCapsStats stats;
  stats.caps = faired.regions;
  stats.kept_caps = faired.unanchored_regions;
  const std::vector<Vec3f> cut_positions = mesh.positions;
  mesh.positions = faired.positions;
  report(0.7);

  // Hold the vertices that entered carved space where the cut put them and
  // blend the displacement of the cap around them down to zero: weight
  // min(1, rings / kBlendRings) by the number of edges to the nearest held
  // vertex. Only vertices the blend moved need checking again.
  constexpr std::uint8_t kFar = 255;
  std::vector<std::uint8_t> rings(n, kFar);                 // edges to the nearest held vertex, kFar beyond kBlendRings
  std::vector<std::array<std::uint32_t, 3>> cap_triangles;  // those with a free vertex: all the blend walks
  for (const auto& t : mesh.triangles)
    if (free[t[0]] || free[t[1]] || free[t[2]]) cap_triangles.push_back(t);
  std::vector<std::uint32_t> to_check;
  for (std::uint32_t v = 0; v < n; ++v)
    if (free[v]) to_check.push_back(v), ++stats.cap_vertices;
  for (int round = 0; !to_check.empty(); ++round) {
    const std::vector<std::uint8_t> carved = in_carved_space(mesh, to_check, filled, before_cut, opts.grid_is_bound);
    std::vector<std::uint32_t> held;
    for (std::size_t i = 0; i < to_check.size(); ++i)
      if (carved[i]) held.push_back(to_check[i]);
    if (held.empty()) break;
    if (round == kBlendRounds) {
      // Still in carved space: those caps go back to the cut's lids.
      std::vector<std::uint8_t> revert(faired.regions, 0);
      for (const std::uint32_t v : held) revert[static_cast<std::size_t>(faired.region[v])] = 1;
      for (std::uint32_t v = 0; v < n; ++v)
        if (faired.region[v] >= 0 && revert[static_cast<std::size_t>(faired.region[v])])
          mesh.positions[v] = cut_positions[v];
      for (const std::uint8_t r : revert) stats.kept_caps += r;
      break;
    }
    stats.pinned_vertices += held.size();
    for (const std::uint32_t v : held) rings[v] = 0;
    for (int ring = 1; ring <= kBlendRings; ++ring)
      for (const auto& t : cap_triangles)
        for (int k = 0; k < 3; ++k)
          if (rings[t[k]] == ring - 1)
            for (int m = 1; m < 3; ++m) {
              const std::uint32_t w = t[(k + m) % 3];
              if (free[w] && rings[w] > ring) rings[w] = static_cast<std::uint8_t>(ring);
            }
    to_check.clear();
    for (std::uint32_t v = 0; v < n; ++v) {
      if (!free[v] || rings[v] == kFar) continue;
      const float weight = static_cast<float>(rings[v]) / kBlendRings;
      mesh.positions[v] = cut_positions[v] + (faired.positions[v] - cut_positions[v]) * weight;
      if (rings[v] > 0) to_check.push_back(v);
    }
  }
  for (std::size_t v = 0; v < n; ++v) {
    const Vec3f d = mesh.positions[v] - cut_positions[v];
    stats.max_move_m = std::max(stats.max_move_m, static_cast<double>(norm(d)));
  }
  report(1);
  return stats;
}

}  // namespace holefill::fill
