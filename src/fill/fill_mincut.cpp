// Minimum s-t cut labelling of UNSEEN voxels (see fill.h). The solver is
// detail/flow_grid.h (Boykov-Kolmogorov on a tiled grid), the graph's
// construction from the volume's runs detail/cut_graph.h; this file is the
// cut on a volume: the classes of the voxels, the coarse problem and the
// blocks it leaves to the exact one, and the relabelling. Large problems go
// coarse to fine (see MinCutOptions::coarse_factor), so that the exact
// graph covers only the neighbourhood of the cut.
#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include "core/parallel.h"
#include "core/stopwatch.h"
#include "fill/detail/cut_graph.h"
#include "fill/detail/flow_grid.h"
#include "fill/mincut.h"

namespace holefill::fill {
namespace {

using namespace detail;

using volume::Element;
using volume::Volume;

// Runs fn on `threads` worker threads (0 = all cores).
template <class Fn>
void in_arena(int threads, Fn fn) {
  tbb::task_arena arena(arena_threads(threads));
  arena.execute(fn);
}

// The coarse problem's blocks are at most this many voxels a side. A face
// between two blocks carries up to f^2 voxel faces each way, and a block up
// to 6 f^2 faces toward a terminal: both must fit the solver's widths.
constexpr int kMaxCoarseFactor = 8;
static_assert(2 * kMaxCoarseFactor * kMaxCoarseFactor < kMaxFaceCapacity);
static_assert(6 * kMaxCoarseFactor * kMaxCoarseFactor <= kMaxTerminal);

// The cut problem of fill.h on a volume, exact or coarse to fine.
class VolumeCut {
 public:
  VolumeCut(Volume& volume, const MinCutOptions& opts) : volume_(volume), opts_(opts), dims_(volume.dims()) {
    box_ = opts.box ? intersect(*opts.box, Box::of(dims_)) : Box::of(dims_);
  }

  MinCutStats run() {
    MinCutStats stats;
    if (box_.is_empty()) return stats;
    Stopwatch clock;
    base_ = classify();
    stats.unseen = count_nodes(base_);
    int f = opts_.coarse_factor;
    if (f == 0) f = stats.unseen > kExactLimit ? 4 : 1;
    stats.coarse_factor = f;
    report(0.05);
    if (f > 1) {
      factor_ = f;
      cdims_ = {(dims_.x + f - 1) / f, (dims_.y + f - 1) / f, (dims_.z + f - 1) / f};
      stats.coarse_nodes = solve_coarse(stats);
      choose_refined_blocks();
      fine_ = refine();
      base_ = {};  // the exact problem needs only the refined classes
    }
    stats.coarse_s = clock.lap();
    const ClassLines& fine_lines = f > 1 ? fine_ : base_;
    FlowGrid fine(dims_);
    build(fine, fine_lines, 1);
    stats.nodes = fine.nodes();
    stats.graph_bytes = std::max(stats.graph_bytes, fine.bytes() + fine_lines.bytes());
    stats.build_s = clock.lap();
    stats.cut_faces = fine.max_flow(opts_.threads, [&](double t) { report(0.55 + 0.35 * t); });
    stats.graph_bytes = std::max(stats.graph_bytes, fine.bytes() + fine_lines.bytes());
    stats.flow_s = clock.lap();
    stats.outside = relabel(fine, fine_lines);
    stats.relabel_s = clock.lap();
    report(1.0);
    return stats;
  }

 private:
  void report(double fraction) const {
    if (opts_.progress) opts_.progress("min-cut", fraction);
  }

  // The class of every voxel: EMPTY and SEEN in front are source, SEEN on
  // or behind the surface sink, UNSEEN a node in the box and sink outside.
  ClassLines classify() const {
    return ClassLines(dims_, opts_.threads, [&](int y, int z, std::vector<ClassRun>& out) {
      thread_local std::vector<volume::SideRun> sides;
      sides.clear();
      volume_.encoded_line(y, z).side_runs(sides);
      const bool in_box = y >= box_.y0 && y <= box_.y1 && z >= box_.z0 && z <= box_.z1;
      const std::size_t first = out.size();
      for (std::size_t i = 0; i < sides.size(); ++i) {
        const std::int32_t a = sides[i].begin, b = i + 1 < sides.size() ? sides[i + 1].begin : dims_.x;
        switch (sides[i].side) {
          case volume::Side::kEmpty:
          case volume::Side::kFront: append_run(out, first, a, kSource); break;
          case volume::Side::kBehind: append_run(out, first, a, kSink); break;
          case volume::Side::kUnseen: {
            if (!in_box || b <= box_.x0 || a > box_.x1) {
              append_run(out, first, a, kSink);
              break;
            }
            const std::int32_t na = std::max(a, box_.x0), nb = std::min(b, box_.x1 + 1);
            if (a < na) append_run(out, first, a, kSink);
            append_run(out, first, na, kNode);
            if (nb < b) append_run(out, first, nb, kSink);
            break;
          }
        }
      }
    });
  }

  std::int64_t count_nodes(const ClassLines& lines) const {
    std::int64_t n = 0;
    for (int z = box_.z0; z <= box_.z1; ++z)
      for (int y = box_.y0; y <= box_.y1; ++y) {
        const auto runs = lines.line(y, z);
        for (std::size_t i = 0; i + 1 < runs.size(); ++i)
          if (runs[i].cls == kNode) n += runs[i + 1].begin - runs[i].begin;
      }
    return n;
  }

  // Builds the graph of `lines` in `grid`, whose cells are blocks of f^3
  // voxels (f = 1: the voxels): the nodes of a block are one node, faces
  // inside a block tie its voxels together, faces between blocks are the
  // capacities. Two passes: the tiles that hold nodes, then the capacities.
  void build(FlowGrid& grid, const ClassLines& lines, int f) const {
    MarkTiles mark{grid, f};
    visit_faces_in_slabs(lines, dims_, box_, f, opts_.threads, mark);
    grid.allocate();
    report(f > 1 ? 0.1 : 0.4);
    if (f == 1) {
      ExactGraph exact{grid};
      visit_faces_in_slabs(lines, dims_, box_, f, opts_.threads, exact);
    } else {
      BlockGraph blocks{grid, f};
      visit_faces_in_slabs(lines, dims_, box_, f, opts_.threads, blocks);
    }
    grid.finalize_terminals();
  }

  // Solves the problem with the UNSEEN voxels of each block as one node
  // (capacities: the fine faces between them); records per block its label
  // and whether it touches the source and the sink.
  std::int64_t solve_coarse(MinCutStats& stats) {
    FlowGrid coarse(cdims_);
    build(coarse, base_, factor_);
    coarse.max_flow(opts_.threads, [&](double t) { report(0.15 + 0.15 * t); });
    const std::size_t cells = static_cast<std::size_t>(cdims_.count());
    stats.graph_bytes = coarse.bytes() + base_.bytes() + cells * 2;
    // 0 no UNSEEN, 1 inside, 2 outside; bit 2: touches the source, bit 3: the sink.
    coarse_label_.assign(cells, 0);
    for (int cz = 0; cz < cdims_.z; ++cz)
      for (int cy = 0; cy < cdims_.y; ++cy)
        for (int cx = 0; cx < cdims_.x; ++cx) {
          if (!coarse.has_tile(cx, cy, cz)) continue;
          const std::int32_t s = coarse.slot(cx, cy, cz);
          if (!coarse.is_node(s)) continue;
          std::uint8_t label = coarse.source_side(s) ? 2 : 1;
          if (coarse.touches_source(s)) label |= 4;
          if (coarse.touches_sink(s)) label |= 8;
          coarse_label_[(static_cast<std::size_t>(cz) * cdims_.y + cy) * cdims_.x + cx] = label;
        }
    return coarse.nodes();
  }

  // Blocks solved exactly: those whose UNSEEN voxels touch both terminals,
  // those on the wrong side of a terminal they touch, and those next to a
  // block of the other label; then one block more all round.
  void choose_refined_blocks() {
    const std::size_t cells = coarse_label_.size();
    std::vector<std::uint8_t> seed(cells, 0);
    for (int cz = 0; cz < cdims_.z; ++cz)
      for (int cy = 0; cy < cdims_.y; ++cy)
        for (int cx = 0; cx < cdims_.x; ++cx) {
          const std::size_t cell = (static_cast<std::size_t>(cz) * cdims_.y + cy) * cdims_.x + cx;
          const std::uint8_t label = coarse_label_[cell];
          if (!label) continue;
          const int side = label & 3;
          const bool touches_source = label & 4, touches_sink = label & 8;
          bool refine =
              (touches_source && touches_sink) || (side == 2 && touches_sink) || (side == 1 && touches_source);
          for (int d = 0; d < 6 && !refine; ++d) {
            const int nx = cx + kDx[d], ny = cy + kDy[d], nz = cz + kDz[d];
            if (nx < 0 || ny < 0 || nz < 0 || nx >= cdims_.x || ny >= cdims_.y || nz >= cdims_.z) continue;
            const std::uint8_t other = coarse_label_[(static_cast<std::size_t>(nz) * cdims_.y + ny) * cdims_.x + nx];
            refine = other && (other & 3) != side;
          }
          seed[cell] = refine;
        }
    refined_.assign(cells, 0);
    for (int cz = 0; cz < cdims_.z; ++cz)
      for (int cy = 0; cy < cdims_.y; ++cy)
        for (int cx = 0; cx < cdims_.x; ++cx) {
          if (!seed[(static_cast<std::size_t>(cz) * cdims_.y + cy) * cdims_.x + cx]) continue;
          for (int z = std::max(0, cz - 1); z <= std::min(cdims_.z - 1, cz + 1); ++z)
            for (int y = std::max(0, cy - 1); y <= std::min(cdims_.y - 1, cy + 1); ++y)
              for (int x = std::max(0, cx - 1); x <= std::min(cdims_.x - 1, cx + 1); ++x)
                refined_[(static_cast<std::size_t>(z) * cdims_.y + y) * cdims_.x + x] = 1;
        }
  }

  // The classes of the exact problem: nodes in refined blocks stay nodes,
  // the others take their block's label.
  ClassLines refine() const {
    const int f = factor_;
    return ClassLines(dims_, opts_.threads, [&](int y, int z, std::vector<ClassRun>& out) {
      const auto runs = base_.line(y, z);
      const std::size_t first = out.size();
      const std::size_t row = (static_cast<std::size_t>(z / f) * cdims_.y + y / f) * cdims_.x;
      for (std::size_t i = 0; i + 1 < runs.size(); ++i) {
        if (runs[i].cls != kNode) {
          append_run(out, first, runs[i].begin, static_cast<std::uint8_t>(runs[i].cls));
          continue;
        }
        const std::int32_t a = runs[i].begin, b = runs[i + 1].begin;
        for (std::int32_t c = a / f; c <= (b - 1) / f; ++c) {
          const std::size_t cell = row + static_cast<std::size_t>(c);
          const std::uint8_t cls = refined_[cell] ? kNode : ((coarse_label_[cell] & 3) == 2 ? kUnseenOut : kUnseenIn);
          append_run(out, first, std::max(a, c * f), cls);
        }
      }
    });
  }

  // UNSEEN voxels on the source side become EMPTY.
  std::int64_t relabel(const FlowGrid& fine, const ClassLines& lines) {
    std::vector<std::int64_t> outside(static_cast<std::size_t>(dims_.z), 0);
    in_arena(opts_.threads, [&] {
      tbb::parallel_for(box_.z0, box_.z1 + 1, [&](int z) {
        std::vector<Element> line(static_cast<std::size_t>(dims_.x));
        std::int64_t n = 0;
        for (int y = box_.y0; y <= box_.y1; ++y) {
          const auto runs = lines.line(y, z);
          bool read = false;
          for (std::size_t i = 0; i + 1 < runs.size(); ++i) {
            const auto cls = static_cast<std::uint8_t>(runs[i].cls);
            if (cls != kUnseenOut && cls != kNode) continue;
            if (!read) {
              volume_.read_line(y, z, line);
              read = true;
            }
            for (std::int32_t x = runs[i].begin; x < runs[i + 1].begin; ++x) {
              if (cls == kNode && !fine.source_side(fine.slot(x, y, z))) continue;
              line[static_cast<std::size_t>(x)] = Element::empty();
              ++n;
            }
          }
          if (read) volume_.write_line(y, z, line);
        }
        outside[static_cast<std::size_t>(z)] = n;
      });
    });
    std::int64_t total = 0;
    for (const std::int64_t n : outside) total += n;
    return total;
  }

  Volume& volume_;
  const MinCutOptions& opts_;
  Dims dims_;
  Box box_;
  int factor_ = 1;
  Dims cdims_;
  ClassLines base_, fine_;                  // the classes, before and after the coarse cut
  std::vector<std::uint8_t> coarse_label_;  // per block, see solve_coarse
  std::vector<std::uint8_t> refined_;       // per block: solved exactly
};

}  // namespace

MinCutStats fill_mincut(volume::Volume& volume, const MinCutOptions& opts) {
  if (opts.box && opts.box->is_empty()) throw InputError("min-cut: the box is empty");
  if (opts.coarse_factor < 0 || opts.coarse_factor > kMaxCoarseFactor)
    throw InputError("min-cut: coarse_factor " + std::to_string(opts.coarse_factor) + " not in [0, " +
                     std::to_string(kMaxCoarseFactor) + "]");
  return VolumeCut(volume, opts).run();
}

}  // namespace holefill::fill
