#pragma once
// holefill::mesh: what is computed on triangle meshes: marching cubes over a
// sampled scalar field, the topology report, and the triangle-fan hole
// filler of Firestone's thesis (section 2.2.1), extended to meshes of
// several components.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "core/core.h"

namespace holefill::mesh {

// ---------------------------------------------------------------------------
// Marching cubes

// A scalar field sampled on a regular grid of dims() samples. Values below
// the iso level are inside, values at or above it outside. NaN means "no
// data": a cube with a NaN corner emits no triangles (the result then has
// boundaries there). Implementations must allow concurrent calls of
// sample_row from several threads (the contouring runs over z slabs in
// parallel) and are asked for each row a bounded number of times.
class ScalarSampler {
 public:
  virtual ~ScalarSampler() = default;
  virtual Dims dims() const = 0;
  // Fills out[0 .. dims().x) with the samples of row (y, z).
  virtual void sample_row(int y, int z, std::span<float> out) const = 0;
};

// A dense field held in memory, x fastest, then y, then z.
class DenseSampler final : public ScalarSampler {
 public:
  DenseSampler(std::span<const float> values, Dims dims);
  Dims dims() const override { return dims_; }
  void sample_row(int y, int z, std::span<float> out) const override;

 private:
  std::span<const float> values_;
  Dims dims_;
};

struct MarchingCubesOptions {
  float iso = 0.0f;         // iso level, in the field's units
  Vec3f origin{};           // position of sample (0,0,0), output units
  float voxel_size = 1.0f;  // spacing of samples, output units (> 0)
  int threads = 0;          // worker threads; 0 = all cores
  ProgressFn progress{};    // optional, stage "extract"
};

// Marching cubes puts each vertex at least this fraction of the edge from
// both ends of its grid edge (a power of two: exact in float next to a grid
// index below 2^16).
inline constexpr float kMinCrossingFraction = 1.0f / 256.0f;

// Contours the field at opts.iso into an indexed mesh without duplicate
// vertices (one vertex per crossed grid edge). Samples outside the grid
// count as outside, so with no NaN samples the result is always a closed
// 2-manifold (every edge in exactly two faces, every vertex link a single
// cycle), whatever the values, including values exactly at the iso level
// (a surface cut by the grid border is closed half a voxel outside the grid):
// ambiguous faces are resolved by one fixed rule that depends only on the
// face's four corners (inside corners are kept apart), so neighbouring cubes
// always agree. Each vertex lies strictly inside its grid edge: at the
// linear-interpolation crossing, kept kMinCrossingFraction off both ends
// (a sample exactly at the iso level would otherwise put the vertices of
// several edges on one grid point), so no two vertices coincide and no face
// has zero area, as long as float resolves 1/256 voxel at the output
// coordinates (fewer than 2^16 samples per axis and coordinates within 2^12
// voxels of zero). Triangles face outward (toward larger values). The
// result is the same for any number of threads. Throws InputError if the
// options are invalid.
Mesh marching_cubes(const ScalarSampler& field, const MarchingCubesOptions& opts = {});

// The Euler characteristic of marching cubes' output, cube by cube: entry m
// is four times the share of V - E + F that a cube with inside corners m
// (bit x + 2y + 4z for corner (x, y, z)) contributes. Summed over every cube
// of a grid padded with outside samples, it is 4 (V - E + F) of the mesh;
// so topology can be counted, and changed locally, without a mesh.
const std::array<std::int8_t, 256>& cube_euler_x4();

// ---------------------------------------------------------------------------
// Topology report

struct TopologyReport {
  std::size_t vertices = 0;           // referenced by at least one face
  std::size_t isolated_vertices = 0;  // referenced by no face (not counted above)
  std::size_t edges = 0;              // distinct undirected edges
  std::size_t faces = 0;
  std::size_t components = 0;            // connected through shared vertices
  std::size_t boundary_loops = 0;        // closed chains of boundary edges
  std::size_t boundary_edges = 0;        // edges in exactly one face
  std::size_t nonmanifold_edges = 0;     // edges in three or more faces
  std::size_t nonmanifold_vertices = 0;  // faces around it not one edge-connected fan
  std::size_t degenerate_faces = 0;      // a repeated index or zero area
  std::size_t duplicate_faces = 0;       // same vertex set as an earlier face
  std::int64_t euler = 0;                // V - E + F
  bool is_manifold = false;              // no non-manifold edge or vertex
  bool is_closed = false;                // manifold and no boundary edge
  // Sum over components of (2 - chi - b) / 2. For a mesh without
  // non-manifold edges or repeated-index faces; where faces meet at a
  // vertex only (a pinched vertex, as an open scan mesh has where two holes
  // touch), that vertex is first split into one copy per edge-connected
  // fan, as a topology counter must do, and the genus is that of the split
  // mesh (its components are then those through edges). None otherwise.
  std::optional<std::int64_t> genus;
  // Genus of the component with most faces, counted the same way.
  std::optional<std::int64_t> largest_component_genus;
  std::size_t largest_component_faces = 0;
  std::size_t split_vertices = 0;  // extra copies made at pinched vertices to count the genus
};

// Computes the report in O(F log F). Indices must be < positions.size()
// (InputError otherwise).
TopologyReport topology_report(const Mesh& mesh);

// The corners of a triangle list grouped by vertex: corner c = 3 * face + k
// is face `face`'s corner at vertex triangles[face][k]; each vertex's
// corners are in increasing order. O(F); indices must be < vertex_count.
struct VertexCorners {
  std::vector<std::uint32_t> first;  // vertex v's corners are corners[first[v] .. first[v + 1])
  std::vector<std::uint32_t> corners;
  std::span<const std::uint32_t> of(std::size_t v) const {
    return {corners.data() + first[v], corners.data() + first[v + 1]};
  }
};
VertexCorners vertex_corners(std::span<const std::array<std::uint32_t, 3>> triangles, std::size_t vertex_count);

// The report as named fields: the one set of keys that the command line's
// JSON, the viewer's API and Python's report dicts all use. A value is a
// count, a flag, or nothing (a genus the report could not count).
struct ReportField {
  std::string_view key;
  std::variant<std::int64_t, bool, std::monostate> value;
};
std::vector<ReportField> report_fields(const TopologyReport& report);
// The fields into a JSON object (nlohmann::json or alike: json[key] takes a
// count, a flag or nullptr), as the command line and the viewer serve them.
template <class Json>
void write_report_fields(Json& json, const TopologyReport& report) {
  for (const ReportField& field : report_fields(report))
    std::visit(
        [&](const auto& value) {
          if constexpr (std::is_same_v<std::decay_t<decltype(value)>, std::monostate>) {
            json[std::string(field.key)] = nullptr;
          } else {
            json[std::string(field.key)] = value;
          }
        },
        field.value);
}

// ---------------------------------------------------------------------------
// Triangle-fan hole filling

struct FanFillOptions {
  // Components (connected across edges) with fewer faces than this are
  // dropped as debris before filling; the faces kept are those reachable
  // across edges from every component at least this large. >= 1.
  std::size_t min_component_faces = 16;
};

struct FanFillStats {
  std::size_t removed_faces = 0;   // hole-spanning faces and debris
  std::size_t filled_holes = 0;    // boundary loops closed by a fan
  std::size_t added_vertices = 0;  // fan centres
  std::size_t split_vertices = 0;  // extra copies made at non-manifold vertices
};

struct FanFillResult {
  Mesh mesh;
  FanFillStats stats;
};

// The triangle-fan filler: (1) mark faces by a sweep across edges from every
// component of at least opts.min_component_faces faces; unmarked faces
// (reachable only through a vertex: hole-spanning) are removed; (2) every
// boundary loop, including loops that pass twice through a vertex, is closed
// by a fan around its centroid; (3) every non-manifold vertex is split into
// one copy per edge-connected fan of faces. The output is closed and
// manifold. Throws InputError on out-of-range indices.
FanFillResult fill_fan(const Mesh& mesh, const FanFillOptions& opts = {});

// ---------------------------------------------------------------------------
// Fairing

struct FairOptions {
  // 1: minimise the thin-plate energy (the Laplacian's square): the faired
  // part meets the fixed surface with the same tangent plane. 2: minimise
  // the variation of the Laplacian: with the same curvature too, which
  // continues a curved surface across a hole instead of flattening it (a
  // sphere's cap: docs/evidence/caps.md).
  int continuity = 2;
  int threads = 0;  // regions are solved in parallel; 0 = all cores; the result does not depend on it
};

// What fair_vertices() did.
struct FairResult {
  std::vector<Vec3f> positions;  // every vertex: the faired ones moved, the others as given
  // Per vertex: the region (free vertices connected by edges) it belongs
  // to, in [0, regions), or -1 for a fixed vertex.
  std::vector<std::int32_t> region;
  std::size_t regions = 0;
  // Regions faired on the mesh instead (tangent continuity only): no
  // height field over their plane, or one that ran away.
  std::size_t mesh_regions = 0;
  // Regions left where they were: no fixed vertex around them anchors the
  // solve (e.g. a piece of mesh that is all free).
  std::size_t unanchored_regions = 0;
};

// Moves the vertices with free[v] != 0 so that each region of them (free
// vertices joined by edges) is as smooth as the fixed vertices around it
// allow; fixed vertices stay put. A region is a height field over the plane
// of its area-weighted normal: it is sampled on a square grid of its mean
// edge length, the fixed triangles within a few rings of it give the
// heights around it, and the energy is that of a regular grid, so that it
// measures the surface and not the mesh's irregular connectivity (the
// combinatorial Laplacian of marching cubes' slivers drifts a faired cap
// sideways and misjudges its curvature: docs/evidence/caps.md). Each region is
// one sparse Cholesky solve (Eigen), its free vertices moving along its
// normal only; the fixed heights next to it are held, those farther out
// fitted (their noise smoothed). A region that folds over its plane, whose
// normals largely cancel, or whose solution runs away (rises beyond its own
// radius) is faired on the mesh instead (combinatorial bi-Laplacian, all
// three coordinates). InputError if
// free.size() differs from the vertex count, an index is out of range or
// continuity is not 1 or 2.
FairResult fair_vertices(const Mesh& mesh, std::span<const std::uint8_t> free, const FairOptions& opts = {});

// ---------------------------------------------------------------------------
// Small utilities

// Drops vertices no face references, renumbering the faces.
Mesh compact(const Mesh& mesh);

}  // namespace holefill::mesh
