#pragma once
// holefill::scan: Stanford range scans and their alignment.
//
// A range scan PLY has `element vertex` (x y z, optional confidence or
// intensity) and `element range_grid` (rows x cols cells, each a list of 0
// or 1 vertex index; cell = row * cols + col, `obj_info num_cols` and
// `obj_info num_rows`). Cells run along the scan's local x, rows along local
// y. In a scan's own frame the scanner sits on the +z side and looks along
// -z with parallel lines of sight (measured on the Stanford data).
//
// A .conf file lists `bmesh FILE tx ty tz qx qy qz qw`: the rigid transform
// of that scan into the common (world) frame, p_world = R(q)^T p_scan + t
// (measured on the Stanford files: the usual R(q) p + t is wrong for them).
// `camera` and `mesh` lines are not scans. FILE is relative to the .conf's
// folder.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/core.h"

namespace holefill::scan {

// p_world = R(q)^T * p_scan + t, q = (qx, qy, qz, qw) as written in .conf.
struct RigidTransform {
  Vec3f t{};
  std::array<float, 4> q{0, 0, 0, 1};  // qx, qy, qz, qw; normalized when read

  Vec3f to_world(Vec3f p_scan) const;
  Vec3f to_scan(Vec3f p_world) const;
  Vec3f direction_to_world(Vec3f d_scan) const;  // rotation only
  Vec3f direction_to_scan(Vec3f d_world) const;
};

// The transform whose scan frame has the given orthonormal, right-handed
// axes and origin, all in world coordinates:
// to_world(p) = origin + p.x * x_axis + p.y * y_axis + p.z * z_axis.
RigidTransform transform_from_axes(Vec3f x_axis, Vec3f y_axis, Vec3f z_axis, Vec3f origin);

// a.then(b): first a, then b, as one transform (b.to_world(a.to_world(p))).
RigidTransform compose(const RigidTransform& a, const RigidTransform& b);

// A random rigid motion about `center` (a point, world): rotation by
// rotation_rad times a standard normal variate about a uniformly random
// axis, then a translation of translation_m times a standard normal variate
// per axis. compose(pose, random_motion(...)) misaligns a pose: the virtual
// scanner's misalignment, and the jitter that measures how sensitive a
// reconstruction is to its poses.
RigidTransform random_motion(Vec3f center, float translation_m, float rotation_rad, std::mt19937_64& rng);

struct RangeScan {
  std::string name;  // file name, for messages
  int cols = 0, rows = 0;
  std::vector<Vec3f> points;       // scan frame, metres
  std::vector<float> confidence;   // per point in [0, 1] if the file has it, else empty
  std::vector<std::int32_t> grid;  // rows * cols: point index, or -1 for no point
};

// Reads a range scan PLY (ascii or binary, LF or CRLF). InputError naming
// the file and element/cell for: missing range_grid or obj_info sizes, grid
// size != rows*cols, a cell with more than one index or an index >= vertex
// count, a vertex listed by two cells, non-finite coordinates. A float
// `confidence` vertex property, if present, is read (clamped to [0, 1]).
// IoError if the file cannot be read.
RangeScan read_range_scan(const std::filesystem::path& path);

struct ConfEntry {
  std::filesystem::path file;  // resolved against the .conf's folder
  RigidTransform to_world;
  int line = 0;  // 1-based line in the .conf
};

// Reads a .conf; InputError "bun.conf:3: bmesh needs a file and 7 numbers,
// found 5" for malformed lines; unknown keywords are errors too, `camera`
// and `mesh` lines are skipped. IoError if the file cannot be read.
std::vector<ConfEntry> read_conf(const std::filesystem::path& path);

// The parser behind read_conf: `text` is the file's contents (LF or CRLF),
// `name` names it in messages, `folder` resolves the scan files. Blank lines
// and lines starting with '#' are skipped. Besides malformed lines it
// rejects non-numeric or non-finite numbers ("bun.conf:4: bmesh field qx:
// 'abc' is not a number") and a zero quaternion. Never touches the file
// system.
std::vector<ConfEntry> parse_conf(std::string_view text, std::string_view name, const std::filesystem::path& folder);

struct TriangulateOptions {
  // Triangles with an edge longer than this many times the median grid
  // spacing are dropped (they bridge depth discontinuities). > 1.
  float max_edge_factor = 4.0f;
  // Confidence falls off linearly to 0 within this many grid cells of the
  // grid's boundary and of holes (as VRIP does). >= 0.
  float edge_falloff_cells = 3.0f;
};

// A triangulated range scan in its own frame, with per-vertex unit normals
// (area-weighted, facing the scanner: n.z > 0) and confidence in [0, 1]:
// the cosine between the normal and the line of sight (+z), times the
// file's confidence if present, times the falloff near boundaries.
struct ScanMesh {
  Mesh mesh;                      // scan frame; vertices = the scan's points
  std::vector<Vec3f> normals;     // per vertex
  std::vector<float> confidence;  // per vertex
  float grid_spacing_m = 0;       // median distance between grid neighbours
};

ScanMesh triangulate(const RangeScan& scan, const TriangulateOptions& opts = {});

struct AlignedScan {
  RangeScan scan;
  RigidTransform to_world;
  ScanMesh mesh;  // scan frame
};

// Reads a .conf and every scan it lists (in parallel), triangulated.
// InputError naming the .conf line for a missing scan file, and naming the
// .conf when it lists no scans or none of its scans holds a point.
std::vector<AlignedScan> load_scans(const std::filesystem::path& conf, const TriangulateOptions& opts = {},
                                    const ProgressFn& progress = {});

// ---------------------------------------------------------------------------
// Writing scans in the Stanford format.

enum class ScanFormat { kAscii, kBinary };

// Writes a range scan PLY: obj_info num_cols / num_rows, element vertex
// (float x y z, plus float confidence when scan.confidence is not empty)
// and element range_grid (list uchar int vertex_indices), through
// write_file_atomically. InputError if the scan is inconsistent (grid size,
// indices).
void write_range_scan(const RangeScan& scan, const std::filesystem::path& path,
                      ScanFormat format = ScanFormat::kBinary);

// Writes a .conf of `bmesh FILE tx ty tz qx qy qz qw` lines (FILE as given,
// normally relative to the .conf's folder), atomically.
void write_conf(std::span<const ConfEntry> entries, const std::filesystem::path& path);

// `entries` with each file named relative to the folder of `conf_path` (a
// .conf about to be written elsewhere than the one read), or absolute where
// no relative path exists (another drive).
std::vector<ConfEntry> files_relative_to(std::span<const ConfEntry> entries, const std::filesystem::path& conf_path);

// ---------------------------------------------------------------------------
// The virtual scanner: orthographic range grids of a triangle mesh.

enum class ViewLayout {
  kFibonacci,  // view directions evenly spread on the sphere (Fibonacci spiral)
  kTurntable,  // a ring around world +y (the turntable axis), raised by
               // SimOptions::elevation_deg, plus top and bottom views when
               // there are at least 4 views; with a turntable (SimOptions::
               // turntable_height_m) no bottom view, as it would look up from
               // under the table: the ring takes its place
};

struct SimOptions {
  int views = 8;                               // number of scans, [1, 1000]
  ViewLayout layout = ViewLayout::kFibonacci;  // where the scanners sit
  // Distance between grid samples in metres (> 0); 0 = the bounding box
  // diagonal / 200.
  float spacing_m = 0;
  // Standard deviation of Gaussian noise added to each range (along the
  // line of sight), metres, >= 0.
  float noise_sigma_m = 0;
  // Standard deviation of the random translation (per axis, metres) and of
  // the random rotation angle (radians) applied to each written transform
  // (misalignment), >= 0. The points stay exact in their scan frames.
  float misalign_translation_m = 0;
  float misalign_rotation_rad = 0;
  // Hits on surfaces seen at more than this angle from the line of sight
  // are dropped, as a real triangulation scanner loses them. (0, 90].
  float max_incidence_deg = 85;
  int margin_cells = 2;    // empty cells around the object's silhouette, [0, 1000]
  std::uint64_t seed = 1;  // random seed for noise and misalignment
  // Parts of the surface that return no data in any view (a dark or shiny
  // patch, a base on a turntable): every hit whose direction from the
  // centre of the mesh's bounding box lies within half_angle_deg of
  // `direction` is dropped. Holes with a known true surface, for measuring
  // how a filler closes them.
  struct NoDataCap {
    Vec3f direction{0, 1, 0};   // world, need not be unit (not zero)
    float half_angle_deg = 30;  // (0, 180]
  };
  std::vector<NoDataCap> no_data_caps{};
  // A turntable the object stands on, as statues are scanned: the solid
  // half-space of world points with y < (the mesh's lowest vertex y) +
  // turntable_height_m (metres, finite; 0 = the object stands on it, > 0
  // sinks its bottom into the table, < 0 lifts it off). The table blocks
  // lines of sight and returns no points: a line of sight whose first hit
  // is the table returns nothing, so do hits on the object below its top
  // plane, and every line of sight of a view that looks up from below the
  // horizontal (it comes from under the table, the scanner being far away).
  // A hit exactly on the plane is kept; range noise is added after this
  // test. Empty = no table.
  std::optional<float> turntable_height_m{};
  // Turntable layout only: the ring views sit this many degrees above the
  // horizontal, looking down toward the centre; [-89, 89]. With a table a
  // negative elevation sees nothing (see above).
  float elevation_deg = 0;
};

struct SimulatedScan {
  RangeScan scan;                // scan frame: scanner on +z looking along -z
  RigidTransform to_world;       // as written: includes the misalignment
  RigidTransform true_to_world;  // exact pose of the virtual scanner
};

// Scans `mesh` (world frame, metres) from opts.views orthographic views
// around the centre of its bounding box. Each grid sample is a line of sight
// parallel to the view direction; the first surface hit along it (the
// nearest to the scanner, whatever its orientation) gives the point.
// A turntable (opts.turntable_height_m) hides what lies under its plane; the
// grids still cover the whole mesh's silhouette.
// Cost: O(triangles + covered samples) per view (a depth buffer, exact for
// parallel lines of sight). InputError for an empty mesh, an index out of
// range, non-finite positions, an option out of range (a turntable height
// that is not finite included), or a grid that would exceed 64M cells.
std::vector<SimulatedScan> simulate(const Mesh& mesh, const SimOptions& opts = {});

// Writes DIR/scan_<i>.ply for every scan and DIR/scans.conf (bmesh lines
// with the written transforms) so that load_scans(DIR/"scans.conf") reads
// them back. Creates DIR if needed (IoError if it cannot).
void write_scans(const std::filesystem::path& dir, std::span<const SimulatedScan> scans,
                 ScanFormat format = ScanFormat::kBinary);

}  // namespace holefill::scan
