#pragma once
// The cut problem's graph, built from a volume's runs (fill.h's
// fill_mincut): each line of voxels as runs of one class (ClassLines), a
// walk over every face that has a node on at least one side (visit_faces),
// and its visitors that fill a FlowGrid (detail/flow_grid.h) with the
// voxels as nodes (ExactGraph) or with blocks of f^3 voxels as nodes
// (BlockGraph, the coarse problem).
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/parallel.h"
#include "fill/detail/flow_grid.h"
#include "volume/volume.h"

namespace holefill::fill::detail {
// Internal to the one file that builds the cut (fill_mincut.cpp), so that
// the compiler inlines the visitors into the walk as it would there.
namespace {

// Voxel classes while building the graph.
constexpr std::uint8_t kSource = 0;  // outside: EMPTY, SEEN in front, beyond the border
constexpr std::uint8_t kSink = 1;    // inside: SEEN on or behind the surface
constexpr std::uint8_t kNode = 2;    // UNSEEN (in the box): to be labelled

// The classes of a volume's voxels for the cut, as runs per line: every
// line (y, z) is a list of maximal runs of one class, closed by a sentinel
// run that begins at dims.x. Runs make the graph's construction cost
// O(runs + nodes) instead of O(voxels): most UNSEEN voxels lie in long runs
// deep inside the object or out in space no line of sight crossed.
struct ClassRun {
  std::uint32_t begin : 28;  // read as int (a bit-field narrower than int promotes to int)
  std::uint32_t cls : 4;
};
static_assert(sizeof(ClassRun) == 4);
static_assert(volume::kMaxDimension < (1 << 28));
inline ClassRun class_run(std::int32_t begin, std::uint8_t cls) { return {static_cast<std::uint32_t>(begin), cls}; }

// kSource, kSink and kNode, and for UNSEEN voxels that the coarse cut
// labelled (outside the refined blocks): on the outside (a source for the
// exact graph, EMPTY afterwards) or the inside (a sink, left UNSEEN).
constexpr std::uint8_t kUnseenOut = 3;
constexpr std::uint8_t kUnseenIn = 4;
constexpr bool is_source(std::uint8_t cls) { return cls == kSource || cls == kUnseenOut; }

class ClassLines {
 public:
  ClassLines() = default;
  // Builds every line by calling make(y, z, out), which appends the runs of
  // line (y, z) (without the sentinel) to out; slices in parallel.
  template <class Make>
  ClassLines(Dims dims, int threads, Make make) : dims_(dims) {
    border_[1] = class_run(dims.x, kSource);
    std::vector<std::vector<ClassRun>> slabs(static_cast<std::size_t>(dims.z));
    std::vector<std::vector<std::uint32_t>> counts(static_cast<std::size_t>(dims.z));
    tbb::task_arena(arena_threads(threads)).execute([&] {
      tbb::parallel_for(0, dims.z, [&](int z) {
        auto& runs = slabs[static_cast<std::size_t>(z)];
        auto& n = counts[static_cast<std::size_t>(z)];
        n.resize(static_cast<std::size_t>(dims.y));
        for (int y = 0; y < dims.y; ++y) {
          const std::size_t before = runs.size();
          make(y, z, runs);
          runs.push_back(class_run(dims.x, kSource));  // sentinel
          n[static_cast<std::size_t>(y)] = static_cast<std::uint32_t>(runs.size() - before);
        }
      });
    });
    std::size_t total = 0;
    for (const auto& slab : slabs) total += slab.size();
    runs_.reserve(total);
    first_.reserve(static_cast<std::size_t>(dims.y) * dims.z + 1);
    for (int z = 0; z < dims.z; ++z) {
      std::size_t at = runs_.size();
      for (const std::uint32_t n : counts[static_cast<std::size_t>(z)]) {
        first_.push_back(at);
        at += n;
      }
      runs_.insert(runs_.end(), slabs[static_cast<std::size_t>(z)].begin(), slabs[static_cast<std::size_t>(z)].end());
      slabs[static_cast<std::size_t>(z)] = {};
    }
    first_.push_back(runs_.size());
  }

  // The runs of line (y, z) with their sentinel; lines beyond the border
  // are one source run.
  std::span<const ClassRun> line(int y, int z) const {
    if (y < 0 || z < 0 || y >= dims_.y || z >= dims_.z) return border_;
    const std::size_t i = static_cast<std::size_t>(y) + static_cast<std::size_t>(dims_.y) * z;
    return {runs_.data() + first_[i], first_[i + 1] - first_[i]};
  }
  bool has_node(int y, int z) const {
    for (const ClassRun& r : line(y, z))
      if (r.cls == kNode) return true;
    return false;
  }
  std::size_t bytes() const { return runs_.capacity() * sizeof(ClassRun) + first_.capacity() * sizeof(first_[0]); }

 private:
  Dims dims_;
  std::vector<ClassRun> runs_;
  std::vector<std::size_t> first_;  // per line: its first run; one more at the end
  std::array<ClassRun, 2> border_{class_run(0, kSource), class_run(0, kSource)};  // a line beyond the border
};

// Appends a run of class cls at x to `out`, merged with the run before it
// (from `first` on) if that has the same class.
inline void append_run(std::vector<ClassRun>& out, std::size_t first, std::int32_t x, std::uint8_t cls) {
  if (out.size() == first || out.back().cls != cls) out.push_back(class_run(x, cls));
}

// Visits every face of the grid that has a node on at least one side, once,
// in the box's lines (and the faces between them and their neighbours):
//   v.node_run(y, z, a, b): the nodes [a, b) of line (y, z), once each;
//   v.terminal(y, z, a, b, source): each node [a, b) of line (y, z) has one
//     face toward the source (source = true) or the sink;
//   v.link(axis, y, z, a, b): each node [a, b) of line (y, z) has a face
//     toward the node after it along axis (0 x, 1 y, 2 z).
// Beyond the grid's border is source. Lines of one z are visited in order,
// slices in order. Only the lines of z in [z_first, z_last] are walked (the
// faces toward z + 1 of the last included): a line's visits write to its
// own cells and those of the line after it.
template <class Visitor>
[[gnu::always_inline]] inline void visit_faces(const ClassLines& lines, Dims dims, const Box& box, Visitor& v,
                                               int z_first = std::numeric_limits<int>::min(),
                                               int z_last = std::numeric_limits<int>::max()) {
  // Faces between line (y, z) (lower) and the next line along axis.
  auto between = [&](int axis, int y, int z) {
    const int y2 = axis == 1 ? y + 1 : y, z2 = axis == 2 ? z + 1 : z;
    const auto lo = lines.line(y, z), hi = lines.line(y2, z2);
    std::size_t i = 0, j = 0;
    std::int32_t x = 0;
    while (x < dims.x) {
      const std::int32_t end = std::min(lo[i + 1].begin, hi[j + 1].begin);
      const auto a = static_cast<std::uint8_t>(lo[i].cls), b = static_cast<std::uint8_t>(hi[j].cls);
      if (a == kNode && b == kNode)
        v.link(axis, y, z, x, end);
      else if (a == kNode)
        v.terminal(y, z, x, end, is_source(b));
      else if (b == kNode)
        v.terminal(y2, z2, x, end, is_source(a));
      x = end;
      if (lo[i + 1].begin == end) ++i;
      if (hi[j + 1].begin == end) ++j;
    }
  };
  for (int z = std::max(box.z0 - 1, z_first); z <= std::min(box.z1, z_last); ++z) {
    for (int y = box.y0 - 1; y <= box.y1; ++y) {
      const bool here = y >= box.y0 && z >= box.z0 && lines.has_node(y, z);
      if (here) {
        const auto runs = lines.line(y, z);
        for (std::size_t i = 0; i + 1 < runs.size(); ++i) {
          if (runs[i].cls != kNode) continue;
          const std::int32_t a = runs[i].begin, b = runs[i + 1].begin;
          v.node_run(y, z, a, b);
          v.terminal(y, z, a, a + 1, i == 0 || is_source(static_cast<std::uint8_t>(runs[i - 1].cls)));
          v.terminal(y, z, b - 1, b, i + 2 == runs.size() || is_source(static_cast<std::uint8_t>(runs[i + 1].cls)));
          if (b - a > 1) v.link(0, y, z, a, b - 1);
        }
      }
      // Toward y + 1 (within this slice) and toward z + 1.
      if (z >= box.z0 && (here || (y + 1 <= box.y1 && lines.has_node(y + 1, z)))) between(1, y, z);
      if (y >= box.y0 && (here || (z + 1 <= box.z1 && lines.has_node(y, z + 1)))) between(2, y, z);
    }
  }
}

// visit_faces on `threads` threads, for a visitor that only writes to the
// cells of a FlowGrid whose cells are `f` lines deep in z (each thread
// works on a copy): slabs of whole tile layers of cells, the even
// slabs side by side, then the odd ones. A slab writes to its own tiles and
// the first layer of the next slab's, so no two slabs that run at once
// touch one tile, and a cell's capacities, sums of integers, come out the
// same in any order.
template <class Visitor>
void visit_faces_in_slabs(const ClassLines& lines, Dims dims, const Box& box, int f, int threads, Visitor& v) {
  const int slab = 4 * kTile * f;  // lines
  const auto slab_of = [&](int z) { return z >= 0 ? z / slab : -((-z + slab - 1) / slab); };
  const int first = slab_of(box.z0 - 1), last = slab_of(box.z1);
  tbb::task_arena(arena_threads(threads)).execute([&] {
    for (int parity = 0; parity < 2; ++parity)
      tbb::parallel_for(0, (last - first) / 2 + 1, [&](int i) {
        const int k = first + 2 * i + parity;
        // A copy of its own: the visitor's fields then stay in registers
        // (the grid's byte stores could alias the shared one's).
        Visitor local = v;
        if (k <= last) visit_faces(lines, dims, box, local, k * slab, k * slab + slab - 1);
      });
  });
}

// Visitors of visit_faces that build a FlowGrid whose cells are blocks of
// f^3 voxels (f = 1: the voxels). MarkTiles: the tiles that hold nodes.
struct MarkTiles {
  FlowGrid& grid;
  int f;
  void node_run(int y, int z, std::int32_t a, std::int32_t b) {
    for (std::int32_t c = a / f; c <= (b - 1) / f; ++c) grid.mark(c, y / f, z / f);
  }
  void terminal(int, int, std::int32_t, std::int32_t, bool) {}
  void link(int, int, int, std::int32_t, std::int32_t) {}
};

// Every voxel a node, every face a capacity of 1.
struct ExactGraph {
  FlowGrid& grid;
  void node_run(int y, int z, std::int32_t a, std::int32_t b) {
    for (std::int32_t x = a; x < b; ++x) grid.make_node(grid.slot(x, y, z));
  }
  void terminal(int y, int z, std::int32_t a, std::int32_t b, bool source) {
    for (std::int32_t x = a; x < b; ++x) grid.add_terminal(grid.slot(x, y, z), source, 1);
  }
  void link(int axis, int y, int z, std::int32_t a, std::int32_t b) {
    const int dx = axis == 0, dy = axis == 1, dz = axis == 2;
    for (std::int32_t x = a; x < b; ++x) {
      grid.add_capacity(grid.slot(x, y, z), 2 * axis, 1);
      grid.add_capacity(grid.slot(x + dx, y + dy, z + dz), 2 * axis + 1, 1);
    }
  }
};

// The nodes of a block are one node: faces inside a block tie its voxels
// together, faces between blocks add up to the capacities.
struct BlockGraph {
  FlowGrid& grid;
  int f;
  // Calls fn(block column, voxels of [a, b) in it) for the blocks [a, b) crosses.
  template <class Fn>
  void blocks(std::int32_t a, std::int32_t b, Fn fn) const {
    for (std::int32_t c = a / f; c <= (b - 1) / f; ++c) fn(c, std::min(b, (c + 1) * f) - std::max(a, c * f));
  }
  void node_run(int y, int z, std::int32_t a, std::int32_t b) {
    blocks(a, b, [&](std::int32_t c, int) { grid.make_node(grid.slot(c, y / f, z / f)); });
  }
  void terminal(int y, int z, std::int32_t a, std::int32_t b, bool source) {
    blocks(a, b, [&](std::int32_t c, int n) { grid.add_terminal(grid.slot(c, y / f, z / f), source, n); });
  }
  void link(int axis, int y, int z, std::int32_t a, std::int32_t b) {
    if (axis == 0) {
      // Voxel x links to x + 1; a face between blocks where x + 1 is a
      // multiple of f.
      for (std::int32_t next = (a / f + 1) * f; next - 1 < b; next += f) {
        grid.add_capacity(grid.slot(next / f - 1, y / f, z / f), 0, 1);
        grid.add_capacity(grid.slot(next / f, y / f, z / f), 1, 1);
      }
      return;
    }
    const int along = axis == 1 ? y : z;
    if ((along + 1) % f != 0) return;  // inside a block
    const int y2 = (axis == 1 ? y + 1 : y) / f, z2 = (axis == 2 ? z + 1 : z) / f;
    blocks(a, b, [&](std::int32_t c, int n) {
      grid.add_capacity(grid.slot(c, y / f, z / f), 2 * axis, n);
      grid.add_capacity(grid.slot(c, y2, z2), 2 * axis + 1, n);
    });
  }
};

}  // namespace
}  // namespace holefill::fill::detail
