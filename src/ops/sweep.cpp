// The double-buffered sweeps of the thesis operators (Firestone, sections
// 3.3-3.5) and of Nooruddin & Turk's whole-model morphology.
//
// Every sweep is written in gather form: the new value of each voxel of the
// centre line is decided from the old 3x3 block of lines around it, so each
// worker writes only its own centre lines and slabs of z are independent.
// The new lines are collected and swapped into the volume after all workers
// finished (double buffering without a second volume); the swapped-out old
// lines are the undo record.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "ops/detail/scanline_cache.h"
#include "ops/ops.h"

namespace holefill::ops {

namespace {

using volume::Element;
using volume::EncodedLine;
using volume::State;
using volume::state_bit;
using volume::Volume;

constexpr std::uint8_t kEmptyBit = state_bit(State::kEmpty);
constexpr std::uint8_t kUnseenBit = state_bit(State::kUnseen);
constexpr std::uint8_t kSeenBit = state_bit(State::kSeen);

// A 6-neighbour rule: a voxel whose state is in `from` and that has a
// 6-neighbour whose state is in `trigger` becomes `to`. Each set is one or
// two states, compared as bytes so that the loops vectorise.
struct MorphRule {
  std::uint8_t from_a, from_b, trig_a, trig_b;
  Element to;
  std::uint8_t from_mask() const { return static_cast<std::uint8_t>((1u << from_a) | (1u << from_b)); }
  std::uint8_t trig_mask() const { return static_cast<std::uint8_t>((1u << trig_a) | (1u << trig_b)); }
};

MorphRule morph_rule(Operator op) {
  constexpr auto e = static_cast<std::uint8_t>(State::kEmpty);
  constexpr auto u = static_cast<std::uint8_t>(State::kUnseen);
  constexpr auto s = static_cast<std::uint8_t>(State::kSeen);
  switch (op) {
    case Operator::kErode: return {u, u, e, e, Element::empty()};
    case Operator::kDilate: return {e, e, u, u, Element::unseen()};
    case Operator::kErodeAll: return {u, s, e, e, Element::empty()};
    case Operator::kDilateAll: return {e, e, u, s, Element::unseen()};
    case Operator::kExpand: break;
  }
  return {};
}

struct LineOutcome {
  bool skipped = false;
  std::int64_t changed = 0;
};

// Per-worker scratch and the rules of one sweep.
class LineWorker {
 public:
  LineWorker(Operator op, const Box& box, int nx, float sin_tolerance)
      : op_(op), rule_(morph_rule(op)), x0_(box.x0), x1_(box.x1), sin_tolerance_(sin_tolerance) {
    hit_.resize(static_cast<std::size_t>(nx));
    best_rank_.resize(static_cast<std::size_t>(nx));
    best_src_.resize(static_cast<std::size_t>(nx));
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          direction_[dz + 1][dy + 1][dx + 1] =
              normalized(Vec3f{static_cast<float>(dx), static_cast<float>(dy), static_cast<float>(dz)});
  }

  LineOutcome process(detail::ScanlineCache& cache) {
    return op_ == Operator::kExpand ? expand(cache) : morph(cache);
  }

 private:
  LineOutcome morph(detail::ScanlineCache& cache) {
    const MorphRule& r = rule_;
    // The skip test reads only run headers: nothing in the centre can
    // change, or no trigger state occurs in the centre or a 6-neighbour line.
    const std::uint8_t centre_mask = cache.mask(0, 0);
    if (!(centre_mask & r.from_mask())) return {true, 0};
    const int neighbours[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
    std::uint8_t around = centre_mask;
    for (const auto& n : neighbours) around |= cache.mask(n[0], n[1]);
    if (!(around & r.trig_mask())) return {true, 0};

    const auto* c = reinterpret_cast<const std::uint8_t*>(cache.states(0, 0).data());
    std::uint8_t* hit = hit_.data();
    const std::uint8_t ta = r.trig_a, tb = r.trig_b, fa = r.from_a, fb = r.from_b;
    for (int x = x0_; x <= x1_; ++x)
      hit[x] = static_cast<std::uint8_t>((c[x - 1] == ta) | (c[x - 1] == tb) | (c[x + 1] == ta) | (c[x + 1] == tb));
    for (const auto& n : neighbours) {
      if (!(cache.mask(n[0], n[1]) & r.trig_mask())) continue;
      const auto* s = reinterpret_cast<const std::uint8_t*>(cache.states(n[0], n[1]).data());
      for (int x = x0_; x <= x1_; ++x) hit[x] |= static_cast<std::uint8_t>((s[x] == ta) | (s[x] == tb));
    }
    std::uint8_t any = 0;
    for (int x = x0_; x <= x1_; ++x) {
      hit[x] &= static_cast<std::uint8_t>((c[x] == fa) | (c[x] == fb));
      any |= hit[x];
    }
    if (!any) return {false, 0};
    std::span<Element> w = cache.write_copy();
    std::int64_t changed = 0;
    for (int x = x0_; x <= x1_; ++x)
      if (hit[x]) {
        w[x] = r.to;
        ++changed;
      }
    return {false, changed};
  }

  LineOutcome expand(detail::ScanlineCache& cache) {
    const std::uint8_t centre_mask = cache.mask(0, 0);
    if (!(centre_mask & (kEmptyBit | kUnseenBit))) return {true, 0};
    std::uint8_t around = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) around |= cache.mask(dy, dz);
    if (!(around & kSeenBit)) return {true, 0};

    const std::span<const State> c = cache.states(0, 0);
    std::fill(best_rank_.begin() + x0_, best_rank_.begin() + x1_ + 1, -1);
    bool any = false;
    const int nx = static_cast<int>(c.size());
    const int sx0 = x0_ - 1, sx1 = std::min(x1_ + 1, nx - 1);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        if (!(cache.mask(dy, dz) & kSeenBit)) continue;
        const detail::ScanlineCache::SeenView source = cache.seen(dy, dz);
        for (const auto& span : source.spans) {
          for (int sx = std::max(span[0], sx0); sx < std::min(span[1], sx1 + 1); ++sx) {
            // Most SEEN voxels lie inside the band, with only SEEN voxels of
            // the centre line around them: reject those before the normal.
            const bool has_target = (sx + 1 <= x1_ && c[sx + 1] != State::kSeen) ||
                                    (sx >= x0_ && sx <= x1_ && c[sx] != State::kSeen) ||
                                    (sx - 1 >= x0_ && c[sx - 1] != State::kSeen);
            if (!has_target) continue;
            const Element& s = source.elements[sx];
            if (!s.has_normal()) continue;
            const Vec3f n = normalized(s.normal());
            // S = T + (dx, dy, dz); the thesis's sequential loop over S in scan
            // order lets the last S win, so rank S by (dz, dy, dx).
            for (int dx = -1; dx <= 1; ++dx) {
              const int tx = sx - dx;
              if (tx < x0_ || tx > x1_ || c[tx] == State::kSeen) continue;
              if (dx == 0 && dy == 0 && dz == 0) continue;
              const float cosine = dot(n, direction_[dz + 1][dy + 1][dx + 1]);
              if (!(std::abs(cosine) < sin_tolerance_)) continue;
              const int rank = (dz + 1) * 9 + (dy + 1) * 3 + (dx + 1);
              if (rank > best_rank_[tx]) {
                best_rank_[tx] = static_cast<std::int8_t>(rank);
                best_src_[tx] = &s;
                any = true;
              }
            }
          }
        }
      }
    if (!any) return {false, 0};
    std::span<Element> w = cache.write_copy();
    std::int64_t changed = 0;
    for (int x = x0_; x <= x1_; ++x)
      if (best_rank_[x] >= 0) {
        w[x] = *best_src_[x];
        ++changed;
      }
    return {false, changed};
  }

  Operator op_;
  MorphRule rule_;
  int x0_, x1_;
  float sin_tolerance_;
  std::vector<std::uint8_t> hit_;
  std::vector<std::int8_t> best_rank_;
  std::vector<const Element*> best_src_;
  Vec3f direction_[3][3][3];
};

// What one z row of the box produced.
struct RowResult {
  std::vector<std::pair<int, EncodedLine>> lines;  // (y, new line)
  std::int64_t changed = 0, visited = 0, skipped = 0, decoded = 0, encoded = 0;
};

}  // namespace

std::string_view operator_name(Operator op) {
  switch (op) {
    case Operator::kErode: return "erode";
    case Operator::kDilate: return "dilate";
    case Operator::kExpand: return "expand";
    case Operator::kErodeAll: return "erode-all";
    case Operator::kDilateAll: return "dilate-all";
  }
  return "?";
}

std::size_t UndoRecord::memory_bytes() const {
  std::size_t bytes = sizeof(UndoRecord) + (lines.capacity() - lines.size()) * sizeof(Line);
  for (const Line& line : lines) bytes += sizeof(Line) - sizeof(EncodedLine) + line.old_line.memory_bytes();
  return bytes;
}

SweepResult sweep(Volume& volume, Operator op, const SweepOptions& opts) {
  if (!(opts.expand_tolerance_deg > 0.0f && opts.expand_tolerance_deg <= 90.0f))
    throw InputError("expand tolerance " + std::to_string(opts.expand_tolerance_deg) +
                     " degrees: not in (0, 90]");
  if (opts.threads < 0) throw InputError("threads " + std::to_string(opts.threads) + ": must be >= 0");
  const Dims d = volume.dims();
  const Box interior{1, d.x - 2, 1, d.y - 2, 1, d.z - 2};
  const Box box = intersect(opts.box.value_or(Box::of(d)), interior);
  SweepResult result;
  if (box.is_empty()) return result;

  const auto sin_tolerance =
      static_cast<float>(std::sin(static_cast<double>(opts.expand_tolerance_deg) * std::numbers::pi / 180.0));
  std::vector<RowResult> rows(static_cast<std::size_t>(box.z1 - box.z0 + 1));
  auto work = [&](const tbb::blocked_range<int>& range) {
    detail::ScanlineCache cache(volume);
    LineWorker worker(op, box, d.x, sin_tolerance);
    for (int z = range.begin(); z != range.end(); ++z) {
      RowResult& row = rows[static_cast<std::size_t>(z - box.z0)];
      const std::int64_t decodes0 = cache.decodes(), encodes0 = cache.encodes();
      cache.centre_on(box.y0, z);
      for (int y = box.y0; y <= box.y1; ++y) {
        if (y > box.y0) cache.advance();
        const LineOutcome outcome = worker.process(cache);
        ++row.visited;
        row.skipped += outcome.skipped;
        row.changed += outcome.changed;
        if (std::optional<EncodedLine> line = cache.take_written()) row.lines.emplace_back(y, std::move(*line));
      }
      row.decoded = cache.decodes() - decodes0;
      row.encoded = cache.encodes() - encodes0;
    }
  };
  const tbb::blocked_range<int> all(box.z0, box.z1 + 1);
  if (opts.threads == 1) {
    work(all);
  } else {
    tbb::task_arena arena(opts.threads == 0 ? tbb::task_arena::automatic : opts.threads);
    arena.execute([&] { tbb::parallel_for(all, work); });
  }

  for (std::size_t i = 0; i < rows.size(); ++i) {
    RowResult& row = rows[i];
    const int z = box.z0 + static_cast<int>(i);
    for (auto& [y, line] : row.lines) {
      volume.exchange_line(y, z, line);  // `line` now holds the old line
      if (opts.keep_undo) result.undo.lines.push_back({y, z, std::move(line)});
    }
    result.voxels_changed += row.changed;
    result.lines_visited += row.visited;
    result.lines_skipped += row.skipped;
    result.lines_decoded += row.decoded;
    result.lines_encoded += row.encoded;
  }
  return result;
}

void undo(Volume& volume, UndoRecord record) {
  for (auto it = record.lines.rbegin(); it != record.lines.rend(); ++it)
    volume.exchange_line(it->y, it->z, it->old_line);
}

std::int64_t apply_recipe(Volume& volume, std::span<const Step> steps, const SweepOptions& opts) {
  for (const Step& step : steps)
    if (step.sweeps < 1)
      throw InputError("recipe step " + std::string(operator_name(step.op)) + ":" + std::to_string(step.sweeps) +
                       ": sweeps must be >= 1");
  int total = 0;
  for (const Step& step : steps) total += step.sweeps;
  SweepOptions one = opts;
  one.keep_undo = false;
  one.progress = {};
  std::int64_t changed = 0;
  int done = 0;
  for (const Step& step : steps)
    for (int i = 0; i < step.sweeps; ++i) {
      changed += sweep(volume, step.op, one).voxels_changed;
      ++done;
      if (opts.progress) opts.progress(operator_name(step.op), static_cast<double>(done) / total);
    }
  return changed;
}

}  // namespace holefill::ops
