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
    }
  write_.resize(n);
}

void ScanlineCache::centre_on(int y, int z) {
  assert(!dirty_);
  y_ = y;
  z_ = z;
  for (auto& row : slots_)
    for (Slot& s : row) s.drop();
}

void ScanlineCache::advance() {
  assert(!dirty_);
  ++y_;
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
      std::transform(s.elements.begin(), s.elements.end(), s.states.begin(),
                     [](const Element& e) { return e.state; });
      s.has_states = true;
    }
    ++decodes_;
  }
  return s.elements;
}

ScanlineCache::SeenView ScanlineCache::seen(int dy, int dz) {
  Slot& s = slot(dy, dz);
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
