#pragma once
// holefill::extract: the mesh of a volume, by marching cubes, with or without
// VRIP's hole filler (Curless & Levoy 1996; Firestone's thesis, 2.2.2).
//
// The volume is streamed scanline by scanline through a mesh::ScalarSampler
// that decodes each line with Volume::read_line (never a dense copy), so the
// extra memory is a few decoded lines per thread plus the output mesh.
//
// The field contoured, per voxel state (distances in voxel units, positive
// outside, iso level 0):
//   SEEN    its stored signed distance.
//   EMPTY   Fill::kNone: NaN (no data).  Fill::kVrip: +kHoleFillDistanceVoxels.
//   UNSEEN  Fill::kNone: NaN (no data).  Fill::kVrip: -kHoleFillDistanceVoxels.
// Why +-1 voxel: EMPTY and UNSEEN carry no distance, only a side of the
// surface (carved = in front, never seen = behind), so only the sign
// matters. One voxel puts a filled surface on an UNSEEN-EMPTY boundary
// half-way between the two voxel centres, as a seen surface between
// distances +0.5 and -0.5 would be; where a SEEN voxel of distance d meets
// a neighbour of the other sign the crossing is at |d| / (|d| + 1) of the
// edge, as if that neighbour were one voxel beyond the surface. A large
// value (VRIP's ramp end) would instead snap such crossings onto the SEEN
// voxel centre.
// With Fill::kVrip no sample is NaN and samples outside the grid count as
// outside, so the mesh is always a closed 2-manifold (see marching_cubes).
#include <cstdint>
#include <string_view>

#include "core/core.h"
#include "volume/volume.h"

namespace holefill::extract {

// How a volume's holes are closed: the one fill rule of the pipeline
// (pipeline::Filler, reconstruct --fill), extraction (extract --fill), the
// viewer's meshes and Python. Extraction itself closes the surface for
// kVrip and kCut (a cut leaves the inside UNSEEN, which VRIP's rule then
// closes) and leaves it open for kNone and kFan (whose fans close the mesh
// afterwards).
enum class Fill {
  kCut,   // UNSEEN voxels labelled inside or outside by a minimum cut (fill.h), then VRIP's rule
  kVrip,  // UNSEEN = inside, EMPTY = outside (VRIP's hole filler): always closed
  kFan,   // no volume filling; the open mesh is closed by triangle fans (mesh.h)
  kNone,  // contour the SEEN distances only: boundaries where the scans had holes
};

// Whether extraction closes the surface through UNSEEN voxels (kVrip, kCut).
constexpr bool closes_volume(Fill fill) { return fill == Fill::kVrip || fill == Fill::kCut; }

// "cut", "vrip", "fan", "none".
std::string_view name(Fill fill);

// The sample magnitude given to EMPTY (+) and UNSEEN (-) voxels by kVrip,
// in voxel units.
inline constexpr float kHoleFillDistanceVoxels = 1.0f;

// Parses the rules extraction applies on its own, "none" or "vrip";
// InputError naming `option` otherwise.
Fill parse_fill(std::string_view text, std::string_view option = "--fill");
// Parses any rule's name (see name()); InputError naming `option` otherwise.
Fill parse_fill_rule(std::string_view text, std::string_view option);

struct ExtractOptions {
  Fill fill = Fill::kVrip;  // hole filling, see above (kCut extracts as kVrip, kFan as kNone)
  int threads = 0;          // worker threads, >= 0; 0 = all cores; the mesh does not depend on it
  ProgressFn progress{};    // optional, stage "extract", from the calling thread
};

// The mesh of `volume` at distance 0, positions in world metres
// (origin_m + voxel_size_m * voxel index), triangles facing outward (toward
// positive distances). Every grid edge crossed gives one shared vertex.
// Throws InputError if opts.threads < 0.
Mesh extract_mesh(const volume::Volume& volume, const ExtractOptions& opts = {});

// What extract_mesh is estimated to hold at its peak on `volume`, before it
// allocates anything: the grid edges whose two samples lie on different
// sides of the surface (each gives one vertex; with Fill::kVrip the
// outside of the grid counts as outside, so an UNSEEN voxel on the grid's
// faces gives vertices too, and with Fill::kNone only edges between two
// SEEN voxels can), the faces they make (about two a vertex on a closed
// surface), the mesh held twice while the slabs' pieces are joined (and a
// topology report and a writer after, as `holefill extract` runs them), and
// each worker's two padded slices of the grid. Counted from the runs of
// each line and its neighbours: O(runs + SEEN voxels), nothing decoded.
struct ExtractEstimate {
  std::uint64_t crossed_edges = 0;  // the mesh's vertices, about
  std::uint64_t faces = 0;          // about
  std::uint64_t slice_bytes = 0;    // the workers' slices
  std::uint64_t bytes = 0;          // in all
};
ExtractEstimate estimate_extract_memory(const volume::Volume& volume, const ExtractOptions& opts = {});

// The sample extract_mesh contours for one element (see the table above);
// NaN means no data.
float sample_value(const volume::Element& element, Fill fill);

}  // namespace holefill::extract
