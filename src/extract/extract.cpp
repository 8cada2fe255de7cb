#include "extract/extract.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "mesh/mesh.h"

namespace holefill::extract {

namespace {

constexpr float kNoData = std::numeric_limits<float>::quiet_NaN();
// Peak bytes per crossed grid edge of extract_mesh and what `holefill
// extract` does with its mesh after (the topology report, the writer),
// measured on the bunny at 0.5 and 2 mm (peak RSS less the volume's): 145
// to 150 closed, 360 to 370 open (the report of a mesh with boundaries and
// pinched vertices costs more), with a margin.
constexpr std::uint64_t kBytesPerCrossedEdgeClosed = 200;
constexpr std::uint64_t kBytesPerCrossedEdgeOpen = 450;

// Streams the volume to marching cubes one decoded scanline at a time. The
// contouring asks each row a bounded number of times from several threads;
// each thread decodes into its own buffer, and a constant line (the common
// case away from the surface) is filled from its single run without decoding.
class VolumeSampler final : public mesh::ScalarSampler {
 public:
  VolumeSampler(const volume::Volume& volume, Fill fill) : volume_(volume), fill_(fill) {}

  Dims dims() const override { return volume_.dims(); }

  void sample_row(int y, int z, std::span<float> out) const override {
    volume::Element constant;
    if (volume_.line_is_constant(y, z, &constant)) {
      const float value = sample_value(constant, fill_);
      for (float& v : out) v = value;
      return;
    }
    thread_local std::vector<volume::Element> line;
    line.resize(static_cast<std::size_t>(volume_.dims().x));
    volume_.read_line(y, z, line);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = sample_value(line[i], fill_);
  }

 private:
  const volume::Volume& volume_;
  Fill fill_;
};

// The side of the iso surface a run of voxels lies on, as marching cubes
// sees it: outside, inside or no data (no vertex on its edges). A SEEN
// voxel of distance 0 is counted inside (side_runs puts it behind the
// surface); at 1/1024 voxel that rounding hardly moves the count.
enum class Class : std::uint8_t { kOut, kIn, kNone };

struct ClassRun {
  std::int32_t begin = 0;  // the run ends where the next begins, the last at the line's end
  Class cls = Class::kOut;
};

Class class_of(volume::Side side, Fill fill) {
  switch (side) {
    case volume::Side::kFront: return Class::kOut;
    case volume::Side::kBehind: return Class::kIn;
    case volume::Side::kEmpty: return closes_volume(fill) ? Class::kOut : Class::kNone;
    case volume::Side::kUnseen: return closes_volume(fill) ? Class::kIn : Class::kNone;
  }
  return Class::kNone;
}

void class_runs(const volume::EncodedLine& line, Fill fill, std::vector<volume::SideRun>& sides,
                std::vector<ClassRun>& out) {
  sides.clear();
  line.side_runs(sides);
  out.clear();
  for (const volume::SideRun& r : sides) {
    const Class c = class_of(r.side, fill);
    if (out.empty() || out.back().cls != c) out.push_back({r.begin, c});
  }
}

bool crosses(Class a, Class b) { return a != b && a != Class::kNone && b != Class::kNone; }

// Edges along x within a line, and with kVrip those to the outside beyond
// both ends.
std::uint64_t crossings_along(const std::vector<ClassRun>& runs, Fill fill) {
  std::uint64_t n = 0;
  for (std::size_t k = 1; k < runs.size(); ++k) n += crosses(runs[k - 1].cls, runs[k].cls) ? 1 : 0;
  if (closes_volume(fill)) n += (runs.front().cls == Class::kIn ? 1 : 0) + (runs.back().cls == Class::kIn ? 1 : 0);
  return n;
}

// Edges between voxel x of line a and voxel x of line b (both `length`
// voxels long) that cross the surface: a merge of the two run lists.
std::uint64_t crossings_between(const std::vector<ClassRun>& a, const std::vector<ClassRun>& b, std::int32_t length) {
  std::uint64_t n = 0;
  std::size_t i = 0, j = 0;
  std::int32_t x = 0;
  while (x < length) {
    const std::int32_t end_a = i + 1 < a.size() ? a[i + 1].begin : length;
    const std::int32_t end_b = j + 1 < b.size() ? b[j + 1].begin : length;
    const std::int32_t end = std::min(end_a, end_b);
    if (crosses(a[i].cls, b[j].cls)) n += static_cast<std::uint64_t>(end - x);
    x = end;
    if (end == end_a) ++i;
    if (end == end_b) ++j;
  }
  return n;
}

// Voxels inside: with kVrip each has an edge to the outside across a face
// of the grid when its line lies on that face.
std::uint64_t inside_voxels(const std::vector<ClassRun>& runs, std::int32_t length) {
  std::uint64_t n = 0;
  for (std::size_t k = 0; k < runs.size(); ++k)
    if (runs[k].cls == Class::kIn)
      n += static_cast<std::uint64_t>((k + 1 < runs.size() ? runs[k + 1].begin : length) - runs[k].begin);
  return n;
}

}  // namespace

ExtractEstimate estimate_extract_memory(const volume::Volume& volume, const ExtractOptions& opts) {
  const Dims d = volume.dims();
  std::vector<std::vector<ClassRun>> previous(static_cast<std::size_t>(d.y)), current(static_cast<std::size_t>(d.y));
  std::vector<volume::SideRun> sides;
  std::uint64_t edges = 0;
  for (int z = 0; z < d.z; ++z) {
    for (int y = 0; y < d.y; ++y) {
      std::vector<ClassRun>& runs = current[static_cast<std::size_t>(y)];
      class_runs(volume.encoded_line(y, z), opts.fill, sides, runs);
      edges += crossings_along(runs, opts.fill);
      if (y > 0) edges += crossings_between(current[static_cast<std::size_t>(y) - 1], runs, d.x);
      if (z > 0) edges += crossings_between(previous[static_cast<std::size_t>(y)], runs, d.x);
      if (closes_volume(opts.fill)) {
        const int faces = (y == 0 ? 1 : 0) + (y == d.y - 1 ? 1 : 0) + (z == 0 ? 1 : 0) + (z == d.z - 1 ? 1 : 0);
        if (faces > 0) edges += static_cast<std::uint64_t>(faces) * inside_voxels(runs, d.x);
      }
    }
    std::swap(previous, current);
  }
  ExtractEstimate e;
  e.crossed_edges = edges;
  e.faces = 2 * edges;
  // Marching cubes gives each worker two padded slices (values, states and
  // the x- and y-edge ids, 13 bytes a sample) and the z-edge ids (4 more).
  const std::uint64_t workers = opts.threads > 0 ? static_cast<std::uint64_t>(opts.threads)
                                                 : std::max<std::uint64_t>(1, std::thread::hardware_concurrency());
  const std::uint64_t slabs = static_cast<std::uint64_t>(d.z + 8) / 8;  // slabs are at least 8 layers thick
  const auto padded = static_cast<std::uint64_t>(d.x + 2) * static_cast<std::uint64_t>(d.y + 2);
  e.slice_bytes = std::min(workers, slabs) * 30 * padded;
  // A vertex is 12 bytes and a face 12; the slabs' pieces and the joined
  // mesh are held together, and the topology report and the writer that
  // follow hold more again.
  e.bytes = e.slice_bytes + (closes_volume(opts.fill) ? kBytesPerCrossedEdgeClosed : kBytesPerCrossedEdgeOpen) * edges;
  return e;
}

Fill parse_fill(std::string_view text, std::string_view option) {
  if (text == "none") return Fill::kNone;
  if (text == "vrip") return Fill::kVrip;
  throw InputError(std::string(option) + ": '" + std::string(text) + "' is not one of none, vrip");
}

std::string_view name(Fill fill) {
  switch (fill) {
    case Fill::kCut: return "cut";
    case Fill::kVrip: return "vrip";
    case Fill::kFan: return "fan";
    case Fill::kNone: return "none";
  }
  return "?";
}

Fill parse_fill_rule(std::string_view text, std::string_view option) {
  for (const Fill f : {Fill::kCut, Fill::kVrip, Fill::kFan, Fill::kNone})
    if (text == name(f)) return f;
  throw InputError(std::string(option) + ": '" + std::string(text) + "' is not one of cut, vrip, fan, none");
}

float sample_value(const volume::Element& element, Fill fill) {
  switch (element.state) {
    case volume::State::kSeen: return element.distance_voxels();
    case volume::State::kEmpty: return closes_volume(fill) ? kHoleFillDistanceVoxels : kNoData;
    case volume::State::kUnseen: return closes_volume(fill) ? -kHoleFillDistanceVoxels : kNoData;
  }
  return kNoData;
}

Mesh extract_mesh(const volume::Volume& volume, const ExtractOptions& opts) {
  if (opts.threads < 0) throw InputError("extract: threads " + std::to_string(opts.threads) + " is negative");
  const VolumeSampler sampler(volume, opts.fill);
  const auto origin = volume.origin_m();
  mesh::MarchingCubesOptions mc;
  mc.iso = 0.0f;
  mc.origin = {static_cast<float>(origin[0]), static_cast<float>(origin[1]), static_cast<float>(origin[2])};
  mc.voxel_size = static_cast<float>(volume.voxel_size_m());
  mc.threads = opts.threads;
  mc.progress = opts.progress;
  return mesh::marching_cubes(sampler, mc);
}

}  // namespace holefill::extract
