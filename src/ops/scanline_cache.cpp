#include "ops/detail/scanline_cache.h"

#include <algorithm>
#include <cassert>
#include <utility>

namespace holefill::ops::detail {

using volume::Element;
using volume::State;

ScanlineCache::ScanlineCache(const volume::Volume& volume) : volume_(volume) {
  const auto n = static_cast<std::size_t>(volume.dims().x);
  for (auto& row : slots_)
    for (Slot& s : row) {
      s.states.resize(n);
      s.elements.resize(n);
      s.scratch.resize(n);
    }
  write_.resize(n);
}

namespace {

// Rows of lines prefetched ahead of the row that advance() brings in. A
// line's bytes live in their own heap block, so the hardware cannot guess
// them; without the prefetch, decoding is bound by those misses.
constexpr int kPrefetchRows = 3;
// At most this many bytes of a line are prefetched (band lines are short).
constexpr std::size_t kPrefetchBytes = 256;

}  // namespace

void ScanlineCache::prefetch_row(int y) const {
  const Dims d = volume_.dims();
  if (y < 0 || y >= d.y) return;
  for (int z = std::max(z_ - 1, 0); z <= std::min(z_ + 1, d.z - 1); ++z) {
    const auto bytes = volume_.encoded_line(y, z).bytes();
    for (std::size_t at = 0; at < std::min(bytes.size(), kPrefetchBytes); at += 64)
      __builtin_prefetch(bytes.data() + at);
  }
}

void ScanlineCache::centre_on(int y, int z) {
  assert(!dirty_);
  y_ = y;
  z_ = z;
  for (auto& row : slots_)
    for (Slot& s : row) s.drop();
  for (int k = -1; k <= 1 + kPrefetchRows; ++k) prefetch_row(y + k);
}

void ScanlineCache::advance() {
  assert(!dirty_);
  ++y_;
  prefetch_row(y_ + 1 + kPrefetchRows);
  for (auto& row : slots_) {
    std::swap(row[0], row[1]);
    std::swap(row[1], row[2]);
    row[2].drop();  // the old row y - 1, now row y + 2
  }
}

std::uint8_t ScanlineCache::mask(int dy, int dz) {
  Slot& s = slot(dy, dz);
  if (!s.has_mask) {
    s.mask = line(dy, dz).state_mask();
    s.has_mask = true;
  }
  return s.mask;
}

std::span<const State> ScanlineCache::states(int dy, int dz) {
  Slot& s = slot(dy, dz);
  if (!s.has_states) {
    line(dy, dz).decode_states(s.states);
    s.has_states = true;
    ++decodes_;
  }
  return s.states;
}

std::span<const Element> ScanlineCache::elements(int dy, int dz) {
  Slot& s = slot(dy, dz);
  if (!s.has_elements) {
    line(dy, dz).decode(s.elements);
    s.has_elements = true;
    if (!s.has_states) {
      std::transform(s.elements.begin(), s.elements.end(), s.states.begin(), [](const Element& e) { return e.state; });
      s.has_states = true;
    }
    ++decodes_;
  }
  return s.elements;
}

ScanlineCache::SeenView ScanlineCache::seen(int dy, int dz) {
  Slot& s = slot(dy, dz);
  const bool fresh = !s.has_seen;
  if (!s.has_seen && !s.has_elements) {
    line(dy, dz).decode_seen(s.states, s.elements, s.seen_spans);
    s.has_seen = s.has_states = true;
    ++decodes_;
  } else if (!s.has_seen) {
    // Already fully decoded: derive the spans from the states.
    s.seen_spans.clear();
    const int n = static_cast<int>(s.states.size());
    for (int x = 0; x < n;) {
      if (s.states[x] != State::kSeen) {
        ++x;
        continue;
      }
      int e = x;
      while (e < n && s.states[e] == State::kSeen) ++e;
      s.seen_spans.push_back({x, e});
      x = e;
    }
    s.has_seen = true;
  }
  if (fresh)
    for (const auto& span : s.seen_spans)
      std::fill(s.scratch.begin() + span[0], s.scratch.begin() + span[1], kScratchUnset);
  return {s.states, s.elements, s.seen_spans};
}

std::span<Element> ScanlineCache::write_copy() {
  if (!dirty_) {
    Slot& centre = slot(0, 0);
    if (centre.has_elements) {
      std::copy(centre.elements.begin(), centre.elements.end(), write_.begin());
    } else {
      line(0, 0).decode(write_);
      ++decodes_;
    }
    dirty_ = true;
  }
  return write_;
}

std::optional<volume::EncodedLine> ScanlineCache::take_written() {
  if (!dirty_) return std::nullopt;
  dirty_ = false;
  ++encodes_;
  return volume::EncodedLine::encode(write_);
}

}  // namespace holefill::ops::detail
