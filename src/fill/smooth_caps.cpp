// Shaping the caps the cut made (fill.h).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "core/parallel.h"
#include "fill/detail/cap_shape.h"
#include "fill/smooth_caps.h"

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
    // Where each line's queries begin, then the lines in parallel.
    std::vector<std::size_t> first;
    for (std::size_t q = 0; q < queries_.size(); ++q)
      if (queries_[q].line >= 0 && (q == 0 || queries_[q].line != queries_[q - 1].line)) first.push_back(q);
    first.push_back(queries_.size());
    const Dims d = volume_.dims();
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, first.size() - 1), [&](const tbb::blocked_range<std::size_t>& lines) {
          std::vector<State> decoded(static_cast<std::size_t>(d.x));
          std::vector<volume::Element> seen(derived_apart_ ? static_cast<std::size_t>(d.x) : 0);
          std::vector<std::array<int, 2>> seen_spans;
          for (std::size_t l = lines.begin(); l < lines.end(); ++l) {
            const std::int64_t at = queries_[first[l]].line;
            const volume::EncodedLine& line =
                volume_.encoded_line(static_cast<int>(at % d.y), static_cast<int>(at / d.y));
            if (derived_apart_)
              line.decode_seen(decoded, seen, seen_spans);
            else
              line.decode_states(decoded);
            for (std::size_t q = first[l]; q < first[l + 1]; ++q) {
              const auto x = static_cast<std::size_t>(queries_[q].x);
              states[queries_[q].index] = derived_apart_ && decoded[x] == State::kSeen && seen[x].weight_q == 0
                                              ? kDerived
                                              : static_cast<std::uint8_t>(decoded[x]);
            }
          }
        });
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

// Moves the vertices of the caps marked in `shaping` from the cut's
// positions to `target`, holding where the cut put them the vertices that
// would enter carved space and the free corners of triangles that would
// fold (detail::folded_triangles; a fold the lid already had is its own),
// and, in the caps marked `boxed`, those that would leave `box`; and
// blending the displacement round them (see kBlendRings).
struct Settled {
  // Per cap: whether it still entered carved space or folded after the last
  // round (its vertices are then back at the cut's positions).
  std::vector<std::uint8_t> failed;
  std::size_t held = 0;  // vertices held, over all rounds
};
Settled settle(Mesh& mesh, std::span<const Vec3f> target, std::span<const Vec3f> cut_positions,
               const detail::CapRegions& caps, std::span<const std::uint8_t> shaping, const volume::Volume& filled,
               const volume::Volume& before_cut, bool grid_is_bound, std::span<const std::uint8_t> boxed,
               const std::array<Vec3f, 2>& box) {
  const std::size_t n = mesh.positions.size();
  const auto moving = [&](std::uint32_t v) {
    return caps.region[v] >= 0 && shaping[static_cast<std::size_t>(caps.region[v])];
  };
  const std::size_t count = caps.vertices.size();
  std::vector<detail::TrianglePairs> pairs(count);
  std::vector<std::vector<std::uint32_t>> lid_folds(count);
  double bend = 0;
  for (std::size_t r = 0; r < count; ++r) {
    if (!shaping[r]) continue;
    pairs[r] = detail::triangle_pairs(mesh, caps, r);
    lid_folds[r] = detail::folded_triangles(mesh, cut_positions, caps, r, pairs[r], bend);
  }
  Settled settled{.failed = std::vector<std::uint8_t>(count, 0)};
  std::vector<std::uint8_t>& failed = settled.failed;
  constexpr std::uint8_t kFar = 255;
  std::vector<std::uint8_t> rings(n, kFar);  // edges to the nearest held vertex, kFar beyond kBlendRings
  std::vector<std::uint32_t> to_check;
  std::vector<std::array<std::uint32_t, 3>> cap_triangles;  // all the blend walks
  for (std::size_t r = 0; r < count; ++r) {
    if (!shaping[r]) continue;
    for (const std::uint32_t v : caps.vertices[r]) mesh.positions[v] = target[v], to_check.push_back(v);
    for (const std::uint32_t t : caps.triangles[r]) cap_triangles.push_back(mesh.triangles[t]);
  }
  for (int round = 0;; ++round) {
    const std::vector<std::uint8_t> carved = in_carved_space(mesh, to_check, filled, before_cut, grid_is_bound);
    std::vector<std::uint32_t> held;
    for (std::size_t i = 0; i < to_check.size(); ++i) {
      const Vec3f p = mesh.positions[to_check[i]];
      const bool outside_box =
          boxed[static_cast<std::size_t>(caps.region[to_check[i]])] &&
          (p.x < box[0].x || p.y < box[0].y || p.z < box[0].z || p.x > box[1].x || p.y > box[1].y || p.z > box[1].z);
      if (carved[i] || outside_box) held.push_back(to_check[i]);
    }
    for (std::size_t r = 0; r < count; ++r) {
      if (!shaping[r]) continue;
      for (const std::uint32_t t : detail::folded_triangles(mesh, mesh.positions, caps, r, pairs[r], bend)) {
        if (std::binary_search(lid_folds[r].begin(), lid_folds[r].end(), t)) continue;
        for (const std::uint32_t v : mesh.triangles[t])
          if (caps.region[v] == static_cast<std::int32_t>(r) && rings[v] != 0) held.push_back(v);
      }
    }
    if (held.empty()) break;
    if (round == kBlendRounds) {
      for (const std::uint32_t v : held) failed[static_cast<std::size_t>(caps.region[v])] = 1;
      for (std::size_t r = 0; r < count; ++r)
        if (failed[r])
          for (const std::uint32_t v : caps.vertices[r]) mesh.positions[v] = cut_positions[v];
      break;
    }
    std::sort(held.begin(), held.end());
    held.erase(std::unique(held.begin(), held.end()), held.end());
    settled.held += held.size();
    for (const std::uint32_t v : held) rings[v] = 0;
    for (int ring = 1; ring <= kBlendRings; ++ring)
      for (const auto& t : cap_triangles)
        for (int k = 0; k < 3; ++k)
          if (rings[t[k]] == ring - 1)
            for (int m = 1; m < 3; ++m) {
              const std::uint32_t w = t[(k + m) % 3];
              if (moving(w) && rings[w] > ring) rings[w] = static_cast<std::uint8_t>(ring);
            }
    to_check.clear();
    for (std::uint32_t v = 0; v < n; ++v) {
      if (!moving(v) || rings[v] == kFar) continue;
      const float weight = static_cast<float>(rings[v]) / kBlendRings;
      mesh.positions[v] = cut_positions[v] + (target[v] - cut_positions[v]) * weight;
      if (rings[v] > 0) to_check.push_back(v);
    }
  }
  return settled;
}

void validate(const volume::Volume& filled, const volume::Volume& before_cut, const SmoothCapsOptions& opts) {
  if (filled.dims() != before_cut.dims() || filled.voxel_size_m() != before_cut.voxel_size_m() ||
      filled.origin_m() != before_cut.origin_m())
    throw InputError("smooth_caps: the volume before the cut has another shape or frame");
  fill::validate(opts);
}

}  // namespace

void validate(const SmoothCapsOptions& opts) {
  if (opts.continuity != 1 && opts.continuity != 2)
    throw InputError("smooth_caps: continuity " + std::to_string(opts.continuity) + " is not 1 or 2");
  if (!(opts.planar_rim_rms_voxels >= 0 && opts.planar_rim_rms_voxels <= 4))
    throw InputError(fmt::format("smooth_caps: planar_rim_rms_voxels {} not in [0, 4]", opts.planar_rim_rms_voxels));
  if (!(opts.planar_min_rim_angle_deg >= 0 && opts.planar_min_rim_angle_deg <= 90))
    throw InputError(
        fmt::format("smooth_caps: planar_min_rim_angle_deg {} not in [0, 90]", opts.planar_min_rim_angle_deg));
  if (!(opts.planar_max_turn >= 0) || !std::isfinite(opts.planar_max_turn))
    throw InputError(fmt::format("smooth_caps: planar_max_turn {} not >= 0", opts.planar_max_turn));
  if (opts.threads < 0) throw InputError("smooth_caps: threads must be >= 0");
}

namespace {

SmoothCapsStats shape_caps(Mesh& mesh, const volume::Volume& filled, const volume::Volume& before_cut,
                           const SmoothCapsOptions& opts) {
  const auto report = [&](double fraction) {
    if (opts.progress) opts.progress("caps", fraction);
  };
  report(0);
  const std::size_t n = mesh.positions.size();
  const double h = filled.voxel_size_m();
  const std::vector<std::uint8_t> observed = observed_vertices(mesh, filled);
  std::vector<std::uint8_t> free(n);
  for (std::size_t v = 0; v < n; ++v) free[v] = !observed[v];
  const detail::CapRegions caps = detail::cap_regions(mesh, free);
  const std::vector<detail::RimGeometry> rims = detail::measure_rims(mesh, caps, h);
  const std::size_t count = caps.vertices.size();
  report(0.2);

  // Each cap's first choice, and the planar shape wherever the rim is
  // planar (the first choice, or the fallback of a curved cap).
  const std::vector<Vec3f> cut_positions = mesh.positions;
  std::vector<Vec3f> planar = cut_positions;
  std::vector<CapShape> shape(count, CapShape::kCurved);
  std::vector<std::string> reason(count);
  std::vector<std::uint8_t> has_planar(count, 0);
  for (std::size_t r = 0; r < count; ++r) {
    const detail::RimGeometry& rim = rims[r];
    if (rim.rim_vertices < 3) {
      shape[r] = CapShape::kLid, reason[r] = "no rim to shape it from";
      continue;
    }
    const bool planar_rim = rim.rms_m <= opts.planar_rim_rms_voxels * h + 0.02 * rim.radius_m;
    if (planar_rim) has_planar[r] = detail::place_planar(mesh, caps, r, rim, planar);
    if (opts.rule == CapRule::kCurved) {
      reason[r] = "curved caps asked for";
    } else if (!planar_rim) {
      reason[r] = "rim not planar";
    } else if (rim.rim_angle_deg < opts.planar_min_rim_angle_deg) {
      reason[r] = "surface meets the rim's plane at a shallow angle";
    } else if (std::abs(rim.turn) > opts.planar_max_turn) {
      reason[r] = "surface curves toward the rim";
    } else if (!has_planar[r]) {
      shape[r] = CapShape::kLid, reason[r] = "crease at a planar rim, but no planar cap fits it";
    } else {
      shape[r] = CapShape::kPlanar, reason[r] = "crease at a planar rim";
    }
  }

  // Curved caps: faired, then checked against the bounds.
  std::vector<std::uint8_t> fair_free(n, 0);
  for (std::size_t r = 0; r < count; ++r)
    if (shape[r] == CapShape::kCurved)
      for (const std::uint32_t v : caps.vertices[r]) fair_free[v] = 1;
  const mesh::FairResult faired =
      mesh::fair_vertices(mesh, fair_free, {.continuity = opts.continuity, .threads = opts.threads});
  report(0.6);
  std::vector<Vec3f> target = cut_positions;
  for (std::size_t r = 0; r < count; ++r) {
    if (shape[r] == CapShape::kPlanar) {
      for (const std::uint32_t v : caps.vertices[r]) target[v] = planar[v];
      continue;
    }
    if (shape[r] != CapShape::kCurved) continue;
    bool moved = false;
    for (const std::uint32_t v : caps.vertices[r])
      target[v] = faired.positions[v], moved |= target[v] != cut_positions[v];
    const char* fault = nullptr;
    if (!moved) {
      fault = "nothing observed anchors a curved cap";
    } else if (detail::out_of_reach(target, cut_positions, caps, r, rims[r], h) > 0) {
      fault = "a curved cap would reach farther than the hole's size warrants";
    }
    if (!fault) continue;
    for (const std::uint32_t v : caps.vertices[r]) target[v] = has_planar[r] ? planar[v] : cut_positions[v];
    shape[r] = has_planar[r] ? CapShape::kPlanar : CapShape::kLid;
    reason[r] = std::string(fault) + (has_planar[r] ? "; planar instead" : "; the cut's lid instead");
  }

  // Carved space, the grid and folds: vertices that would enter the first
  // two or fold are held and blended round; a cap that still does goes
  // back to its lid.
  SmoothCapsStats stats;
  std::vector<std::uint8_t> shaping(count, 0);
  for (std::size_t r = 0; r < count; ++r) shaping[r] = shape[r] != CapShape::kLid;
  // Only a surface that curves toward closing over the hole (turn > 0: a
  // sphere's, a torus's) says the cap may rise beyond what was seen; any
  // other cap stays within the box of the observed vertices grown by two
  // voxels (a base that wraps round a stand, a flange).
  std::vector<Vec3f> observed_points;
  for (std::size_t v = 0; v < n; ++v)
    if (!free[v]) observed_points.push_back(cut_positions[v]);
  std::array<Vec3f, 2> box = bounding_box(observed_points);
  const Vec3f margin{static_cast<float>(2 * h), static_cast<float>(2 * h), static_cast<float>(2 * h)};
  box[0] -= margin, box[1] += margin;
  std::vector<std::uint8_t> boxed(count, 0);
  for (std::size_t r = 0; r < count; ++r) boxed[r] = !(rims[r].turn > 0);
  const Settled settled =
      settle(mesh, target, cut_positions, caps, shaping, filled, before_cut, opts.grid_is_bound, boxed, box);
  stats.pinned_vertices = settled.held;
  for (std::size_t r = 0; r < count; ++r)
    if (settled.failed[r])
      shape[r] = CapShape::kLid, reason[r] += "; but it enters carved space or folds, so the cut's lid";
  report(0.9);

  stats.caps = count;
  for (std::size_t r = 0; r < count; ++r) {
    const detail::RimGeometry& rim = rims[r];
    CapReport c{.shape = shape[r],
                .reason = reason[r],
                .center_m = rim.center,
                .rim_radius_m = rim.radius_m,
                .rim_rms_m = rim.rms_m,
                .rim_angle_deg = rim.rim_angle_deg,
                .turn = rim.turn,
                .vertices = caps.vertices[r].size()};
    for (const std::uint32_t t : caps.triangles[r]) {
      const auto& tri = mesh.triangles[t];
      c.area_m2 += 0.5 * norm(cross(mesh.positions[tri[1]] - mesh.positions[tri[0]],
                                    mesh.positions[tri[2]] - mesh.positions[tri[0]]));
    }
    for (const std::uint32_t v : caps.vertices[r])
      c.max_move_m = std::max(c.max_move_m, static_cast<double>(norm(mesh.positions[v] - cut_positions[v])));
    stats.cap_vertices += c.vertices;
    stats.max_move_m = std::max(stats.max_move_m, c.max_move_m);
    stats.kept_caps += shape[r] == CapShape::kLid;
    stats.planar_caps += shape[r] == CapShape::kPlanar;
    stats.curved_caps += shape[r] == CapShape::kCurved;
    stats.list.push_back(std::move(c));
  }
  std::stable_sort(stats.list.begin(), stats.list.end(),
                   [](const CapReport& a, const CapReport& b) { return a.area_m2 > b.area_m2; });
  for (std::size_t i = 0; i < stats.list.size(); ++i) stats.list[i].id = static_cast<int>(i);
  report(1);
  return stats;
}

}  // namespace

SmoothCapsStats smooth_caps(Mesh& mesh, const volume::Volume& filled, const volume::Volume& before_cut,
                            const SmoothCapsOptions& opts) {
  validate(filled, before_cut, opts);
  tbb::task_arena arena(arena_threads(opts.threads));
  return arena.execute([&] { return shape_caps(mesh, filled, before_cut, opts); });
}

}  // namespace holefill::fill
