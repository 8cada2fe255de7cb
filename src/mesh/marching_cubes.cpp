// Marching cubes with a case table derived from a per-face rule, streamed
// over z slabs in parallel.
//
// Why a derived table: the classic 256-entry tables resolve ambiguous faces
// inconsistently between neighbouring cubes and leave holes. Here every
// cube face joins its crossings by a rule that depends only on the face's
// four corners (each run of inside corners, walked counter-clockwise, is cut
// off by one segment; on an ambiguous face the two inside corners are thus
// kept apart). The neighbour cube sees the same face with the opposite
// orientation and so produces the same segments reversed, which makes every
// face segment an edge of exactly two triangles. Each polygon is fanned from
// an apex that shares no cube face with any vertex it is not adjacent to, so
// no diagonal lies on a cube face (where the neighbour could make it too) and
// every vertex link closes into a single cycle; polygons without such an
// apex would be fanned around an extra centre vertex. With this face rule
// every polygon of the 256 cases has an apex (no case needs a centre; at most
// 5 triangles a cube), but the fallback stays so that the guarantee does not
// hang on that observation. Cubes next to the grid's border see one padding
// layer of outside samples; crossings to it lie halfway out.
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <thread>

#include "core/parallel.h"
#include "mesh/detail/mc_table.h"
#include "mesh/mesh.h"

namespace holefill::mesh {

namespace detail {

namespace {

constexpr std::array<int, 3> corner_coords(int c) { return {c & 1, (c >> 1) & 1, (c >> 2) & 1}; }

constexpr int corner_index(std::array<int, 3> p) { return p[0] | (p[1] << 1) | (p[2] << 2); }

int edge_between(int c0, int c1) {
  for (int e = 0; e < 12; ++e) {
    const auto ends = edge_corners(e);
    if ((ends[0] == c0 && ends[1] == c1) || (ends[0] == c1 && ends[1] == c0)) return e;
  }
  assert(false && "corners are not adjacent");
  return -1;
}

struct Face {
  std::array<int, 4> corners;  // counter-clockwise around the outward normal
};

std::array<Face, 6> cube_faces() {
  std::array<Face, 6> faces{};
  constexpr std::array<std::array<int, 2>, 4> kQuad{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}};
  for (int a = 0; a < 3; ++a) {
    // (u, v, a) is right-handed, so kQuad runs counter-clockwise around +a.
    const int u = (a + 1) % 3;
    const int v = (a + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      Face& face = faces[a * 2 + side];
      for (int k = 0; k < 4; ++k) {
        const auto uv = kQuad[side == 1 ? k : 3 - k];
        std::array<int, 3> p{};
        p[a] = side;
        p[u] = uv[0];
        p[v] = uv[1];
        face.corners[k] = corner_index(p);
      }
    }
  }
  return faces;
}

CubeCase build_case(int mask, const std::array<Face, 6>& faces, const std::array<int, 12>& edge_face_mask) {
  const auto inside = [mask](int c) { return ((mask >> c) & 1) != 0; };
  std::array<int, 12> next{};
  next.fill(-1);
  for (const Face& face : faces) {
    for (int k = 0; k < 4; ++k) {
      const int prev = face.corners[(k + 3) % 4];
      const int cur = face.corners[k];
      if (inside(prev) || !inside(cur)) continue;
      // Entering the inside run at `cur`: the segment goes to where it ends.
      int m = k;
      while (inside(face.corners[(m + 1) % 4])) m = (m + 1) % 4;
      const int e_in = edge_between(prev, cur);
      const int e_out = edge_between(face.corners[m], face.corners[(m + 1) % 4]);
      assert(next[e_in] == -1);
      next[e_in] = e_out;
    }
  }

  CubeCase out;
  std::array<bool, 12> visited{};
  for (int e = 0; e < 12; ++e) {
    const auto ends = edge_corners(e);
    if (inside(ends[0]) == inside(ends[1])) continue;
    out.edge_mask = static_cast<std::uint16_t>(out.edge_mask | (1u << e));
    if (visited[e]) continue;
    std::array<int, 12> poly{};
    int n = 0;
    for (int cur = e; !visited[cur]; cur = next[cur]) {
      assert(next[cur] >= 0);
      visited[cur] = true;
      poly[n++] = cur;
    }
    assert(n >= 3);
    int apex = -1;
    for (int i = 0; i < n && apex < 0; ++i) {
      bool is_valid = true;
      for (int j = 0; j < n && is_valid; ++j) {
        if (j == i || j == (i + 1) % n || j == (i + n - 1) % n) continue;
        if ((edge_face_mask[poly[i]] & edge_face_mask[poly[j]]) != 0) is_valid = false;
      }
      if (is_valid) apex = i;
    }
    const auto put = [&out](int a, int b, int c) {
      out.tris[out.tri_count++] = {static_cast<std::uint8_t>(a), static_cast<std::uint8_t>(b),
                                   static_cast<std::uint8_t>(c)};
    };
    if (apex >= 0) {
      for (int m = 1; m + 1 < n; ++m) put(poly[apex], poly[(apex + m) % n], poly[(apex + m + 1) % n]);
    } else {
      const int centre = out.centre_count++;
      const int begin = centre == 0 ? 0 : out.centre_begin[centre - 1] + out.centre_size[centre - 1];
      out.centre_begin[centre] = static_cast<std::uint8_t>(begin);
      out.centre_size[centre] = static_cast<std::uint8_t>(n);
      for (int i = 0; i < n; ++i) out.centre_edges[begin + i] = static_cast<std::uint8_t>(poly[i]);
      for (int i = 0; i < n; ++i) put(kCentreBase + centre, poly[i], poly[(i + 1) % n]);
    }
  }
  return out;
}

std::array<CubeCase, 256> build_cases() {
  const auto faces = cube_faces();
  std::array<int, 12> edge_face_mask{};
  for (int e = 0; e < 12; ++e) {
    const auto ends = edge_corners(e);
    for (int f = 0; f < 6; ++f) {
      const auto& c = faces[f].corners;
      const auto on_face = [&c](int corner) { return std::find(c.begin(), c.end(), corner) != c.end(); };
      if (on_face(ends[0]) && on_face(ends[1])) edge_face_mask[e] |= 1 << f;
    }
  }
  std::array<CubeCase, 256> cases{};
  for (int mask = 0; mask < 256; ++mask) cases[mask] = build_case(mask, faces, edge_face_mask);
  return cases;
}

}  // namespace

std::array<int, 2> edge_corners(int edge) {
  const int axis = edge / 4;
  const int i = edge % 4;
  // The two other axes, in increasing order, take the bits of i.
  const int lo = axis == 0 ? 1 : 0;
  const int hi = axis == 2 ? 1 : 2;
  std::array<int, 3> p{};
  p[lo] = i & 1;
  p[hi] = i >> 1;
  const int c0 = corner_index(p);
  p[axis] = 1;
  return {c0, corner_index(p)};
}

const std::array<CubeCase, 256>& cube_cases() {
  static const std::array<CubeCase, 256> kCases = build_cases();
  return kCases;
}

}  // namespace detail

// ---------------------------------------------------------------------------

DenseSampler::DenseSampler(std::span<const float> values, Dims dims) : values_(values), dims_(dims) {
  if (dims.x < 0 || dims.y < 0 || dims.z < 0) {
    throw InputError("DenseSampler: negative dims " + std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                     std::to_string(dims.z));
  }
  if (static_cast<std::int64_t>(values.size()) != dims.count()) {
    throw InputError("DenseSampler: " + std::to_string(values.size()) + " values for dims " + std::to_string(dims.x) +
                     "x" + std::to_string(dims.y) + "x" + std::to_string(dims.z) + " (" + std::to_string(dims.count()) +
                     " samples)");
  }
}

void DenseSampler::sample_row(int y, int z, std::span<float> out) const {
  assert(y >= 0 && y < dims_.y && z >= 0 && z < dims_.z);
  assert(static_cast<int>(out.size()) >= dims_.x);
  const std::size_t start = (static_cast<std::size_t>(z) * dims_.y + y) * dims_.x;
  std::copy_n(values_.begin() + static_cast<std::ptrdiff_t>(start), dims_.x, out.begin());
}

namespace {

using detail::CubeCase;

// Sample states; the grid is padded by one outside sample on every side.
constexpr std::uint8_t kOutside = 0;
constexpr std::uint8_t kInside = 1;
constexpr std::uint8_t kNoData = 2;

struct SlabResult {
  std::vector<Vec3f> positions;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::uint32_t bottom_count = 0;  // vertices [0, bottom_count) lie in the slab's bottom slice
  std::uint32_t top_start = 0;     // vertices [top_start, +top_count) lie in its top slice
  std::uint32_t top_count = 0;
  bool has_no_data = false;
};

// One slice of the padded grid: values, states, per-row trim, and the vertex
// ids of its crossed x- and y-edges.
struct Slice {
  std::vector<float> values;
  std::vector<std::uint8_t> states;
  std::vector<int> row_lo, row_hi;  // first/last padded x not outside; lo > hi when none
  std::vector<std::uint32_t> x_ids, y_ids;
};

// Contours cube layers [k0, k1) of the padded grid (layer k spans padded
// slices k and k+1). Vertices are made in a fixed order that does not depend
// on where the slab starts: per slice, its x/y-edge vertices in scan order;
// per layer, its z-edge vertices, then the top slice's, then the centres of
// the layer's cubes. Concatenating slabs (dropping each slab's bottom slice,
// which the previous slab made identically as its top) gives the single-slab
// result.
class SlabContourer {
 public:
  SlabContourer(const ScalarSampler& field, const MarchingCubesOptions& opts, int k0, int k1)
      : field_(field),
        opts_(opts),
        dims_(field.dims()),
        px_(dims_.x + 2),
        py_(dims_.y + 2),
        k0_(k0),
        k1_(k1),
        z_ids_(static_cast<std::size_t>(px_) * py_) {
    for (Slice& s : slices_) {
      const auto n = static_cast<std::size_t>(px_) * py_;
      s.values.assign(n, std::numeric_limits<float>::infinity());
      s.states.assign(n, kOutside);
      s.row_lo.assign(py_, px_);
      s.row_hi.assign(py_, -1);
      s.x_ids.resize(n);
      s.y_ids.resize(n);
    }
  }

  SlabResult run() {
    Slice* bottom = &slices_[0];
    Slice* top = &slices_[1];
    load(k0_, *bottom);
    make_slice_vertices(k0_, *bottom);
    out_.bottom_count = static_cast<std::uint32_t>(out_.positions.size());
    for (int k = k0_; k < k1_; ++k) {
      load(k + 1, *top);
      make_z_vertices(k, *bottom, *top);
      if (k + 1 == k1_) out_.top_start = static_cast<std::uint32_t>(out_.positions.size());
      make_slice_vertices(k + 1, *top);
      if (k + 1 == k1_) out_.top_count = static_cast<std::uint32_t>(out_.positions.size()) - out_.top_start;
      contour_layer(*bottom, *top);
      std::swap(bottom, top);
    }
    return std::move(out_);
  }

 private:
  // Sample position of padded index (i, j, k).
  Vec3f position(float i, float j, float k) const {
    return opts_.origin + Vec3f{i - 1.0f, j - 1.0f, k - 1.0f} * opts_.voxel_size;
  }

  // Where the iso level crosses an edge from a (value v0) to b (v1), as a
  // fraction from a, kept kMinCrossingFraction (1/256) off both ends. Edges to
  // the padding (infinite values) cross halfway.
  //
  // Why the clamp: a sample exactly at the iso level (common: the volume
  // stores quantized distances) is outside, so the interpolated crossing of
  // each crossed edge at it is t = 0 or 1, at that grid point; the vertices
  // of several grid edges then coincide, and a triangle over two of them
  // has zero area (700 on the bunny at 0.5 mm). Three points strictly inside
  // three distinct edges of a cube are never collinear (a line meets a
  // convex body's boundary in two points unless it lies in a face, and in a
  // face a line holds points of one edge only, besides corners), so with t
  // kept off the ends no triangle is degenerate. The bound is a power of two
  // so that i + t is exact in float for grid indices below 2^16; it moves a
  // vertex by at most 1/256 voxel (four steps of the stored distances'
  // quantization, 1/1024 voxel: volume.h), and the smallest triangle it
  // allows (three crossings 1/256 from one corner) has an area near 1e-5
  // voxel^2, far above float rounding at the coordinates mesh.h names. The
  // connectivity depends on the sample states only: topology is untouched.
  float crossing(float v0, float v1) const {
    if (std::isinf(v0) || std::isinf(v1)) return 0.5f;
    const float t = (opts_.iso - v0) / (v1 - v0);
    return t >= 0.0f && t <= 1.0f ? std::clamp(t, kMinCrossingFraction, 1.0f - kMinCrossingFraction) : 0.5f;
  }

  std::uint32_t add_vertex(Vec3f p) {
    out_.positions.push_back(p);
    return static_cast<std::uint32_t>(out_.positions.size() - 1);
  }

  void load(int k, Slice& s) {
    std::fill(s.row_lo.begin(), s.row_lo.end(), px_);
    std::fill(s.row_hi.begin(), s.row_hi.end(), -1);
    if (k == 0 || k == dims_.z + 1) {
      std::fill(s.values.begin(), s.values.end(), std::numeric_limits<float>::infinity());
      std::fill(s.states.begin(), s.states.end(), kOutside);
      return;
    }
    const float iso = opts_.iso;
    for (int j = 1; j <= dims_.y; ++j) {
      const std::size_t row = static_cast<std::size_t>(j) * px_;
      float* values = s.values.data() + row;
      std::uint8_t* states = s.states.data() + row;
      field_.sample_row(j - 1, k - 1, std::span<float>(values + 1, static_cast<std::size_t>(dims_.x)));
      // Branch-free so that it vectorizes; the trim is found afterwards.
      unsigned any_no_data = 0;
      for (int i = 1; i <= dims_.x; ++i) {
        const float v = values[i];
        const unsigned inside = v < iso;
        const unsigned no_data = !(v >= iso) & !inside;  // NaN
        states[i] = static_cast<std::uint8_t>(inside | (no_data << 1));
        any_no_data |= no_data;
      }
      if (any_no_data != 0) out_.has_no_data = true;
      int lo = 1;
      while (lo <= dims_.x && states[lo] == kOutside) ++lo;
      int hi = dims_.x;
      while (hi >= lo && states[hi] == kOutside) --hi;
      s.row_lo[j] = lo <= hi ? lo : px_;
      s.row_hi[j] = lo <= hi ? hi : -1;
    }
  }

  static bool is_crossed(std::uint8_t a, std::uint8_t b) { return (a ^ b) == 1; }

  void make_slice_vertices(int k, Slice& s) {
    for (int j = 0; j < py_; ++j) {
      const std::size_t row = static_cast<std::size_t>(j) * px_;
      const std::uint8_t* states = s.states.data() + row;
      const float* values = s.values.data() + row;
      // x-edges of row j.
      if (s.row_lo[j] <= s.row_hi[j]) {
        const int i0 = std::max(s.row_lo[j] - 1, 0);
        const int i1 = std::min(s.row_hi[j], px_ - 2);
        for (int i = i0; i <= i1; ++i) {
          if (!is_crossed(states[i], states[i + 1])) continue;
          const float t = crossing(values[i], values[i + 1]);
          s.x_ids[row + i] =
              add_vertex(position(static_cast<float>(i) + t, static_cast<float>(j), static_cast<float>(k)));
        }
      }
      // y-edges between rows j and j + 1.
      if (j + 1 < py_) {
        const int i0 = std::min(s.row_lo[j], s.row_lo[j + 1]);
        const int i1 = std::max(s.row_hi[j], s.row_hi[j + 1]);
        const std::uint8_t* states1 = states + px_;
        const float* values1 = values + px_;
        for (int i = i0; i <= i1; ++i) {
          if (!is_crossed(states[i], states1[i])) continue;
          const float t = crossing(values[i], values1[i]);
          s.y_ids[row + i] =
              add_vertex(position(static_cast<float>(i), static_cast<float>(j) + t, static_cast<float>(k)));
        }
      }
    }
  }

  void make_z_vertices(int k, const Slice& b, const Slice& t) {
    for (int j = 0; j < py_; ++j) {
      const int i0 = std::min(b.row_lo[j], t.row_lo[j]);
      const int i1 = std::max(b.row_hi[j], t.row_hi[j]);
      const std::size_t row = static_cast<std::size_t>(j) * px_;
      for (int i = i0; i <= i1; ++i) {
        if (!is_crossed(b.states[row + i], t.states[row + i])) continue;
        const float f = crossing(b.values[row + i], t.values[row + i]);
        z_ids_[row + i] = add_vertex(position(static_cast<float>(i), static_cast<float>(j), static_cast<float>(k) + f));
      }
    }
  }

  void contour_layer(const Slice& b, const Slice& t) {
    const auto& cases = detail::cube_cases();
    std::array<std::uint32_t, 12 + 4> ids{};
    for (int j = 0; j + 1 < py_; ++j) {
      const int lo = std::min({b.row_lo[j], b.row_lo[j + 1], t.row_lo[j], t.row_lo[j + 1]});
      const int hi = std::max({b.row_hi[j], b.row_hi[j + 1], t.row_hi[j], t.row_hi[j + 1]});
      if (lo > hi) continue;
      const std::size_t r0 = static_cast<std::size_t>(j) * px_;
      const std::size_t r1 = r0 + px_;
      const std::uint8_t* b0 = b.states.data() + r0;
      const std::uint8_t* b1 = b.states.data() + r1;
      const std::uint8_t* t0 = t.states.data() + r0;
      const std::uint8_t* t1 = t.states.data() + r1;
      const int i0 = std::max(lo - 1, 0);
      const int i1 = std::min(hi, px_ - 2);
      for (int i = i0; i <= i1; ++i) {
        // Skip 8 cubes at once inside long uniform runs (the solid interior).
        while (i + 8 <= i1) {
          std::uint64_t w0, w1, w2, w3;
          std::memcpy(&w0, b0 + i, 8);
          std::memcpy(&w1, b1 + i, 8);
          std::memcpy(&w2, t0 + i, 8);
          std::memcpy(&w3, t1 + i, 8);
          const unsigned last = b0[i + 8] | b1[i + 8] | t0[i + 8] | t1[i + 8];
          const unsigned last_and = b0[i + 8] & b1[i + 8] & t0[i + 8] & t1[i + 8];
          const bool all_out = (w0 | w1 | w2 | w3) == 0 && last == 0;
          const bool all_in = (w0 & w1 & w2 & w3) == 0x0101010101010101ull && last == 1 && last_and == 1;
          if (!all_out && !all_in) break;
          i += 8;
        }
        const unsigned all = b0[i] | b0[i + 1] | b1[i] | b1[i + 1] | t0[i] | t0[i + 1] | t1[i] | t1[i + 1];
        if ((all & kNoData) != 0) continue;
        const unsigned mask = b0[i] | (b0[i + 1] << 1) | (b1[i] << 2) | (b1[i + 1] << 3) | (t0[i] << 4) |
                              (t0[i + 1] << 5) | (t1[i] << 6) | (t1[i + 1] << 7);
        if (mask == 0 || mask == 255) continue;
        const CubeCase& c = cases[mask];
        const std::size_t at = r0 + i;
        // Cube edge e -> the vertex made for that grid edge.
        const std::array<std::uint32_t, 12> edge_ids{
            b.x_ids[at], b.x_ids[at + px_], t.x_ids[at], t.x_ids[at + px_], b.y_ids[at],      b.y_ids[at + 1],
            t.y_ids[at], t.y_ids[at + 1],   z_ids_[at],  z_ids_[at + 1],    z_ids_[at + px_], z_ids_[at + px_ + 1]};
        std::copy(edge_ids.begin(), edge_ids.end(), ids.begin());
        for (int p = 0; p < c.centre_count; ++p) {
          Vec3f sum{};
          for (int m = 0; m < c.centre_size[p]; ++m) {
            sum += out_.positions[edge_ids[c.centre_edges[c.centre_begin[p] + m]]];
          }
          ids[detail::kCentreBase + p] = add_vertex(sum / static_cast<float>(c.centre_size[p]));
        }
        for (int m = 0; m < c.tri_count; ++m) {
          out_.triangles.push_back({ids[c.tris[m][0]], ids[c.tris[m][1]], ids[c.tris[m][2]]});
        }
      }
    }
  }

  const ScalarSampler& field_;
  const MarchingCubesOptions& opts_;
  Dims dims_;
  int px_, py_;  // padded x and y sizes
  int k0_, k1_;
  std::array<Slice, 2> slices_;
  std::vector<std::uint32_t> z_ids_;
  SlabResult out_;
};

void validate(const ScalarSampler& field, const MarchingCubesOptions& opts) {
  const Dims d = field.dims();
  if (d.x < 0 || d.y < 0 || d.z < 0) {
    throw InputError("marching_cubes: negative field dims " + std::to_string(d.x) + "x" + std::to_string(d.y) + "x" +
                     std::to_string(d.z));
  }
  if (d.x > (1 << 20) || d.y > (1 << 20) || d.z > (1 << 20)) {
    throw InputError("marching_cubes: field dims " + std::to_string(d.x) + "x" + std::to_string(d.y) + "x" +
                     std::to_string(d.z) + " exceed 2^20 per axis");
  }
  if (!std::isfinite(opts.iso)) throw InputError("marching_cubes: iso " + std::to_string(opts.iso) + " is not finite");
  if (!(opts.voxel_size > 0.0f) || !std::isfinite(opts.voxel_size)) {
    throw InputError("marching_cubes: voxel_size " + std::to_string(opts.voxel_size) + " must be finite and > 0");
  }
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(opts.origin[a])) throw InputError("marching_cubes: origin is not finite");
  }
  if (opts.threads < 0) {
    throw InputError("marching_cubes: threads " + std::to_string(opts.threads) + " must be >= 0");
  }
}

// Drops vertices no face references (left by grid edges whose cubes all
// touch no-data samples), keeping the order of the others.
void drop_unreferenced(Mesh& mesh) {
  std::vector<std::uint32_t> remap(mesh.positions.size(), 0);
  for (const auto& t : mesh.triangles) {
    for (std::uint32_t v : t) remap[v] = 1;
  }
  std::uint32_t next = 0;
  for (std::size_t v = 0; v < remap.size(); ++v) {
    if (remap[v] == 0) {
      remap[v] = std::numeric_limits<std::uint32_t>::max();
      continue;
    }
    mesh.positions[next] = mesh.positions[v];
    remap[v] = next++;
  }
  mesh.positions.resize(next);
  for (auto& t : mesh.triangles) {
    for (std::uint32_t& v : t) v = remap[v];
  }
}

}  // namespace

Mesh marching_cubes(const ScalarSampler& field, const MarchingCubesOptions& opts) {
  validate(field, opts);
  const Dims d = field.dims();
  if (d.count() == 0) return {};
  (void)detail::cube_cases();  // build the table outside the parallel region

  tbb::task_arena arena(arena_threads(opts.threads));
  const int layers = d.z + 1;
  const int workers = arena.max_concurrency();
  // A few slabs per worker for balance; each slab re-reads one slice, so
  // slabs are not made thinner than 8 layers. The output does not depend on
  // the split.
  const int slab_layers = std::max(8, (layers + 4 * workers - 1) / (4 * workers));
  const int slab_count = (layers + slab_layers - 1) / slab_layers;
  std::vector<SlabResult> slabs(static_cast<std::size_t>(slab_count));

  const std::thread::id caller = std::this_thread::get_id();
  std::atomic<int> done{0};
  arena.execute([&] {
    tbb::parallel_for(0, slab_count, [&](int s) {
      const int k0 = s * slab_layers;
      const int k1 = std::min(layers, k0 + slab_layers);
      slabs[s] = SlabContourer(field, opts, k0, k1).run();
      const int finished = done.fetch_add(1) + 1;
      if (opts.progress && finished < slab_count && std::this_thread::get_id() == caller) {
        opts.progress("extract", static_cast<double>(finished) / slab_count);
      }
    });
  });

  if (opts.progress) opts.progress("extract", 1.0);

  // Global vertex numbering: slab s drops its bottom slice (s > 0), whose
  // vertices are the previous slab's top slice in the same order.
  std::vector<std::uint64_t> offset(slab_count + 1, 0);
  std::vector<std::uint64_t> tri_offset(slab_count + 1, 0);
  std::vector<std::uint64_t> top_global(slab_count, 0);
  bool has_no_data = false;
  for (int s = 0; s < slab_count; ++s) {
    const SlabResult& r = slabs[s];
    const std::uint32_t dropped = s == 0 ? 0 : r.bottom_count;
    assert(s == 0 || r.bottom_count == slabs[s - 1].top_count);
    offset[s + 1] = offset[s] + (r.positions.size() - dropped);
    tri_offset[s + 1] = tri_offset[s] + r.triangles.size();
    top_global[s] = offset[s] + (r.top_start - dropped);
    has_no_data |= r.has_no_data;
  }
  if (offset[slab_count] > std::numeric_limits<std::uint32_t>::max()) {
    throw NumericError("marching_cubes: " + std::to_string(offset[slab_count]) + " vertices exceed 32-bit indices");
  }

  Mesh mesh;
  mesh.positions.resize(offset[slab_count]);
  mesh.triangles.resize(tri_offset[slab_count]);
  arena.execute([&] {
    tbb::parallel_for(0, slab_count, [&](int s) {
      const SlabResult& r = slabs[s];
      const std::uint32_t dropped = s == 0 ? 0 : r.bottom_count;
      std::copy(r.positions.begin() + dropped, r.positions.end(), mesh.positions.begin() + offset[s]);
      const auto base = static_cast<std::uint32_t>(offset[s]);
      const auto below = s == 0 ? 0u : static_cast<std::uint32_t>(top_global[s - 1]);
      auto* out = mesh.triangles.data() + tri_offset[s];
      for (const auto& t : r.triangles) {
        for (int c = 0; c < 3; ++c) (*out)[c] = t[c] < dropped ? below + t[c] : base + (t[c] - dropped);
        ++out;
      }
      slabs[s] = SlabResult{};
    });
  });
  if (has_no_data) drop_unreferenced(mesh);
  return mesh;
}

}  // namespace holefill::mesh
