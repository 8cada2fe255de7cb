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
#include <string>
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

struct RangeScan {
  std::string name;                 // file name, for messages
  int cols = 0, rows = 0;
  std::vector<Vec3f> points;        // scan frame, metres
  std::vector<float> confidence;    // per point in [0, 1] if the file has it, else empty
  std::vector<std::int32_t> grid;   // rows * cols: point index, or -1 for no point
};

// Reads a range scan PLY (ascii or binary, LF or CRLF). InputError naming
// the file and element/cell for: missing range_grid or obj_info sizes, grid
// size != rows*cols, a cell with more than one index or an index >= vertex
// count, non-finite coordinates.
RangeScan read_range_scan(const std::filesystem::path& path);

struct ConfEntry {
  std::filesystem::path file;  // resolved against the .conf's folder
  RigidTransform to_world;
  int line = 0;                // 1-based line in the .conf
};

// Reads a .conf; InputError "bun.conf:3: bmesh needs a file and 7 numbers,
// found 5" for malformed lines; unknown keywords are errors too, `camera`
// and `mesh` lines are skipped.
std::vector<ConfEntry> read_conf(const std::filesystem::path& path);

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
// InputError naming the .conf line for a missing scan file.
std::vector<AlignedScan> load_scans(const std::filesystem::path& conf,
                                    const TriangulateOptions& opts = {},
                                    const ProgressFn& progress = {});

}  // namespace holefill::scan
