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

#if defined(__SSE2__)
#include <emmintrin.h>
#include <xmmintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "core/parallel.h"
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

// The row's rule (ops.h) as bytes, so that the loops vectorise.
struct ByteRule {
  std::uint8_t from_a, from_b, trig_a, trig_b;
  Element to;
  std::uint8_t from_mask() const { return static_cast<std::uint8_t>((1u << from_a) | (1u << from_b)); }
  std::uint8_t trig_mask() const { return static_cast<std::uint8_t>((1u << trig_a) | (1u << trig_b)); }
};

ByteRule byte_rule(Operator op) {
  const MorphRule& r = operator_info(op).rule;
  const auto b = [](State s) { return static_cast<std::uint8_t>(s); };
  return {b(r.from[0]), b(r.from[1]), b(r.trigger[0]), b(r.trigger[1]),
          r.to == State::kEmpty ? Element::empty() : Element::unseen()};
}

struct LineOutcome {
  bool skipped = false;
  std::int64_t changed = 0;
};

// Per-worker scratch and the rules of one sweep.
class LineWorker {
 public:
  LineWorker(Operator op, const Box& box, int nx, float sin_tolerance)
      : op_(op), rule_(byte_rule(op)), x0_(box.x0), x1_(box.x1), sin_tolerance_(sin_tolerance) {
    hit_.resize(static_cast<std::size_t>(nx));
    best_rank_.resize(static_cast<std::size_t>(nx));
    best_src_.resize(static_cast<std::size_t>(nx));
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          direction_[(dz + 1) * 9 + (dy + 1) * 3 + (dx + 1)] =
              normalized(Vec3f{static_cast<float>(dx), static_cast<float>(dy), static_cast<float>(dz)});
    for (int k = 0; k < kHalf; ++k) {
      const Vec3f dir = k < 13 ? direction_[14 + k] : Vec3f{};
      half_x_[k] = dir.x;
      half_y_[k] = dir.y;
      half_z_[k] = dir.z;
    }
  }

  LineOutcome process(detail::ScanlineCache& cache) {
    return operator_info(op_).kind == OperatorKind::kExpand ? expand(cache) : morph(cache);
  }

 private:
  LineOutcome morph(detail::ScanlineCache& cache) {
    const ByteRule& r = rule_;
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

  // Bit r of the result (r = (dz + 1) * 9 + (dy + 1) * 3 + (dx + 1)) is set
  // when a SEEN voxel S with element `s` may expand to T = S - (dx, dy, dz).
  // The arithmetic is exactly the rule's (normalise the dequantised normal,
  // one float dot per direction), but done once per SEEN voxel and slot
  // decode instead of once per voxel, target line and direction.
  std::uint32_t direction_mask(const Element& s) {
    if (!s.has_normal()) return 0;
    // The mask depends on the quantised normal only, and nearby voxels share
    // normals: a small direct-mapped memo saves most evaluations.
    const std::uint32_t key = static_cast<std::uint32_t>(static_cast<std::uint8_t>(s.normal_q[0])) |
                              static_cast<std::uint32_t>(static_cast<std::uint8_t>(s.normal_q[1])) << 8 |
                              static_cast<std::uint32_t>(static_cast<std::uint8_t>(s.normal_q[2])) << 16;
    std::uint64_t& slot = memo_[(key * 0x9E3779B1u) >> (32 - kMemoBits)];
    const std::uint64_t tag = std::uint64_t{key | (1u << 24)} << 32;
    if ((slot & ~std::uint64_t{0xFFFFFFFFu}) == tag) return static_cast<std::uint32_t>(slot);
    const std::uint32_t m = evaluate_mask(s);
    slot = tag | m;
    return m;
  }

  std::uint32_t evaluate_mask(const Element& s) const {
    const Vec3f n = normalized(s.normal());
    // Ranks 14..26 are the directions of ranks 12..0 negated; the dot of a
    // negated direction is the exact negation (rounding is symmetric), so
    // 13 dots decide all 26. Each lane is dot(n, direction) in dot()'s own
    // evaluation order ((x + y) + z, separate multiplies and adds), so the
    // vector lanes give exactly the scalar results.
    std::uint32_t upper = 0;  // bit k: rank 14 + k qualifies
#if defined(__SSE2__)
    const __m128 nx = _mm_set1_ps(n.x), ny = _mm_set1_ps(n.y), nz = _mm_set1_ps(n.z);
    const __m128 limit = _mm_set1_ps(sin_tolerance_);
    const __m128 magnitude = _mm_castsi128_ps(_mm_set1_epi32(0x7FFFFFFF));
    for (int k = 0; k < kHalf; k += 4) {
      const __m128 cosine =
          _mm_add_ps(_mm_add_ps(_mm_mul_ps(nx, _mm_load_ps(half_x_ + k)), _mm_mul_ps(ny, _mm_load_ps(half_y_ + k))),
                     _mm_mul_ps(nz, _mm_load_ps(half_z_ + k)));
      upper |= static_cast<std::uint32_t>(_mm_movemask_ps(_mm_cmplt_ps(_mm_and_ps(cosine, magnitude), limit))) << k;
    }
    upper &= 0x1FFFu;
#else
    for (int k = 0; k < 13; ++k) {
      const float cosine = n.x * half_x_[k] + n.y * half_y_[k] + n.z * half_z_[k];
      upper |= static_cast<std::uint32_t>(std::abs(cosine) < sin_tolerance_) << k;
    }
#endif
    std::uint32_t lower = 0;  // bit 12 - k: rank 12 - k, the opposite of 14 + k
    for (int k = 0; k < 13; ++k) lower |= ((upper >> k) & 1u) << (12 - k);
    return (upper << 14) | lower;
  }

  LineOutcome expand(detail::ScanlineCache& cache) {
    const std::uint8_t centre_mask = cache.mask(0, 0);
    if (!(centre_mask & (kEmptyBit | kUnseenBit))) return {true, 0};
    std::uint8_t around = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) around |= cache.mask(dy, dz);
    if (!(around & kSeenBit)) return {true, 0};

    // Targets are the non-SEEN voxels of the centre line inside the box; a
    // source can only reach x - 1 .. x + 1, so only SEEN voxels inside the
    // target runs widened by one ("windows") are looked at: in a band of
    // SEEN voxels those are its edges, not its inside.
    std::span<const State> c;
    windows_.clear();
    auto add_targets = [&](int b, int e) {  // non-SEEN centre voxels [b, e)
      b = std::max(b, x0_);
      e = std::min(e, x1_ + 1);
      if (b >= e) return;
      if (!windows_.empty() && windows_.back()[1] >= b - 1) {
        windows_.back()[1] = e + 1;
      } else {
        windows_.push_back({b - 1, e + 1});
      }
    };
    if (centre_mask & kSeenBit) {
      const detail::ScanlineCache::SeenView centre = cache.seen(0, 0);
      c = centre.states;
      int prev = 0;
      for (const auto& span : centre.spans) {
        add_targets(prev, span[0]);
        prev = span[1];
      }
      add_targets(prev, x1_ + 1);
    } else {
      c = cache.states(0, 0);
      add_targets(x0_, x1_ + 1);
    }
    if (windows_.empty()) return {false, 0};
    std::fill(best_rank_.begin() + x0_, best_rank_.begin() + x1_ + 1, -1);
    targets_.clear();
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        if (!(cache.mask(dy, dz) & kSeenBit)) continue;
        const detail::ScanlineCache::SeenView source = cache.seen(dy, dz);
        const std::span<std::uint32_t> masks = cache.seen_scratch(dy, dz);
        // S = T + (dx, dy, dz); the thesis's sequential loop over S in scan
        // order lets the last S win, so rank S by (dz, dy, dx).
        const int base = (dz + 1) * 9 + (dy + 1) * 3;
        std::size_t first = 0;  // the first window that may meet this span or a later one
        for (const auto& span : source.spans) {
          while (first < windows_.size() && windows_[first][1] <= span[0]) ++first;
          for (std::size_t v = first; v < windows_.size() && windows_[v][0] < span[1]; ++v)
            for (int sx = std::max(span[0], windows_[v][0]); sx < std::min(span[1], windows_[v][1]); ++sx) {
              std::uint32_t& m = masks[static_cast<std::size_t>(sx)];
              if (m == detail::ScanlineCache::kScratchUnset) m = direction_mask(source.elements[sx]);
              const std::uint32_t bits = (m >> base) & 7u;  // bit dx + 1
              if (!bits) continue;
              for (int dx = -1; dx <= 1; ++dx) {
                if (!((bits >> (dx + 1)) & 1u)) continue;
                const int tx = sx - dx;
                if (tx < x0_ || tx > x1_ || c[tx] == State::kSeen) continue;
                const int rank = base + dx + 1;
                if (rank > best_rank_[tx]) {
                  if (best_rank_[tx] < 0) targets_.push_back(tx);
                  best_rank_[tx] = static_cast<std::int8_t>(rank);
                  best_src_[tx] = &source.elements[sx];
                }
              }
            }
        }
      }
    if (targets_.empty()) return {false, 0};
    std::span<Element> w = cache.write_copy();
    for (const int x : targets_) w[x] = *best_src_[x];
    return {false, static_cast<std::int64_t>(targets_.size())};
  }

  Operator op_;
  ByteRule rule_;
  int x0_, x1_;
  float sin_tolerance_;
  std::vector<std::uint8_t> hit_;
  std::vector<std::int8_t> best_rank_;
  std::vector<const Element*> best_src_;
  std::vector<std::array<int, 2>> windows_;  // expand: [begin, end) x-ranges of possible sources
  std::vector<int> targets_;                 // expand: the x of each voxel that changes, once
  static constexpr int kMemoBits = 14;
  std::vector<std::uint64_t> memo_ = std::vector<std::uint64_t>(std::size_t{1} << kMemoBits, 0);  // tag << 32 | mask
  static constexpr int kHalf = 16;  // 13 directions of ranks 14..26, padded for vector lanes
  alignas(64) float half_x_[kHalf], half_y_[kHalf], half_z_[kHalf];
  Vec3f direction_[27];  // unit (dx, dy, dz), index (dz + 1) * 9 + (dy + 1) * 3 + (dx + 1)
};

// What one z row of the box produced.
struct RowResult {
  std::vector<std::pair<int, EncodedLine>> lines;  // (y, new line)
  std::int64_t changed = 0, visited = 0, skipped = 0, decoded = 0, encoded = 0;
};

}  // namespace

std::size_t UndoRecord::memory_bytes() const {
  std::size_t bytes = sizeof(UndoRecord) + (lines.capacity() - lines.size()) * sizeof(Line);
  for (const Line& line : lines) bytes += sizeof(Line) - sizeof(EncodedLine) + line.old_line.memory_bytes();
  return bytes;
}

SweepResult sweep(Volume& volume, Operator op, const SweepOptions& opts) {
  if (!(opts.expand_tolerance_deg > 0.0f && opts.expand_tolerance_deg <= 90.0f))
    throw InputError("expand tolerance " + std::to_string(opts.expand_tolerance_deg) + " degrees: not in (0, 90]");
  if (opts.threads < 0) throw InputError("threads " + std::to_string(opts.threads) + ": must be >= 0");
  if (is_diffusion(op))
    throw InputError(std::string(operator_name(op)) + " is a solve, not a sweep: use ops::diffuse or a recipe");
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
    tbb::task_arena arena(arena_threads(opts.threads));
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

}  // namespace holefill::ops
