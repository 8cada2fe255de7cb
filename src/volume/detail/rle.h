#pragma once
// The run encoding shared by the in-memory scanlines (EncodedLine) and the
// .hfv file; see docs/hfv-format.md. Internal to holefill::volume.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "volume/volume.h"

namespace holefill::volume::detail {

// The two top bits of a run header.
enum class RunKind : std::uint8_t {
  kEmpty = 0,         // constant EMPTY run, no payload
  kUnseen = 1,        // constant UNSEEN run, no payload
  kSeenConstant = 2,  // constant SEEN run, one element body
  kSeenVarying = 3,   // varying run of SEEN voxels, one body per voxel
};

// Bytes of a full element body: distance_q int16, weight_q uint16, normal_q
// three int8, little endian.
inline constexpr std::size_t kBodyBytes = 7;
// Run lengths 1..63 fit the header; 63 in the low bits means "64 + a LEB128
// varint follows".
inline constexpr std::uint32_t kShortLengths = 63;
// A varint longer than this cannot encode a length up to kMaxDimension.
inline constexpr int kMaxVarintBytes = 5;

struct RunHeader {
  RunKind kind = RunKind::kEmpty;
  std::uint32_t length = 0;
};

constexpr State state_of(RunKind kind) {
  return kind == RunKind::kEmpty ? State::kEmpty : (kind == RunKind::kUnseen ? State::kUnseen : State::kSeen);
}

inline void put_varint(std::vector<std::uint8_t>& out, std::uint32_t value) {
  while (value >= 0x80) {
    out.push_back(static_cast<std::uint8_t>(value | 0x80));
    value >>= 7;
  }
  out.push_back(static_cast<std::uint8_t>(value));
}

// Reads a varint at p (not beyond end); returns the bytes used, 0 if
// truncated or longer than kMaxVarintBytes.
inline std::size_t get_varint(const std::uint8_t* p, const std::uint8_t* end, std::uint64_t* value) {
  std::uint64_t v = 0;
  for (int i = 0; i < kMaxVarintBytes && p + i < end; ++i) {
    v |= std::uint64_t{p[i] & 0x7Fu} << (7 * i);
    if (!(p[i] & 0x80)) {
      *value = v;
      return static_cast<std::size_t>(i + 1);
    }
  }
  return 0;
}

inline void put_header(std::vector<std::uint8_t>& out, RunKind kind, std::uint32_t length) {
  const auto top = static_cast<std::uint8_t>(static_cast<unsigned>(kind) << 6);
  if (length <= kShortLengths) {
    out.push_back(static_cast<std::uint8_t>(top | (length - 1)));
  } else {
    out.push_back(static_cast<std::uint8_t>(top | kShortLengths));
    put_varint(out, length - (kShortLengths + 1));
  }
}

// Reads a run header at p; returns the bytes used, 0 if truncated or
// malformed (the length is then not trusted). Lengths are >= 1.
inline std::size_t get_header(const std::uint8_t* p, const std::uint8_t* end, RunHeader* header) {
  if (p >= end) return 0;
  header->kind = static_cast<RunKind>(p[0] >> 6);
  const std::uint32_t low = p[0] & 0x3Fu;
  if (low < kShortLengths) {
    header->length = low + 1;
    return 1;
  }
  std::uint64_t extra = 0;
  const std::size_t used = get_varint(p + 1, end, &extra);
  if (used == 0 || extra > std::uint64_t{1} << 31) return 0;
  header->length = static_cast<std::uint32_t>(extra + kShortLengths + 1);
  return 1 + used;
}

inline void put_body(std::uint8_t* out, const Element& e) {
  const auto d = static_cast<std::uint16_t>(e.distance_q);
  out[0] = static_cast<std::uint8_t>(d);
  out[1] = static_cast<std::uint8_t>(d >> 8);
  out[2] = static_cast<std::uint8_t>(e.weight_q);
  out[3] = static_cast<std::uint8_t>(e.weight_q >> 8);
  std::memcpy(out + 4, e.normal_q.data(), 3);
}

// The element of a body. On little-endian hosts it is assembled as one
// 64-bit word in a register: filling the fields one by one and then copying
// the element stalls on store forwarding, which made decoding SEEN runs
// several times slower.
inline Element get_body(const std::uint8_t* p) {
  if constexpr (std::endian::native == std::endian::little) {
    static_assert(offsetof(Element, state) == 0 && offsetof(Element, normal_q) == 1 &&
                  offsetof(Element, distance_q) == 4 && offsetof(Element, weight_q) == 6);
    std::uint32_t distance_weight;  // bytes 0-3 of the body are bytes 4-7 of the element
    std::memcpy(&distance_weight, p, 4);
    const std::uint64_t word = std::uint64_t{static_cast<std::uint8_t>(State::kSeen)} | std::uint64_t{p[4]} << 8 |
                               std::uint64_t{p[5]} << 16 | std::uint64_t{p[6]} << 24 |
                               std::uint64_t{distance_weight} << 32;
    Element e;
    std::memcpy(static_cast<void*>(&e), &word, sizeof word);
    return e;
  }
  Element e;
  e.state = State::kSeen;
  e.distance_q = static_cast<std::int16_t>(static_cast<std::uint16_t>(p[0] | (p[1] << 8)));
  e.weight_q = static_cast<std::uint16_t>(p[2] | (p[3] << 8));
  std::memcpy(e.normal_q.data(), p + 4, 3);
  return e;
}

// Payload bytes that follow a header of this kind and length.
inline std::size_t payload_bytes(const RunHeader& h, std::size_t body_bytes) {
  if (h.kind == RunKind::kSeenConstant) return body_bytes;
  if (h.kind == RunKind::kSeenVarying) return body_bytes * h.length;
  return 0;
}

// The canonical encoding of `voxels` into `out` (cleared first): EMPTY and
// UNSEEN voxels as constant runs; two or more equal SEEN elements as a
// constant SEEN run; every other SEEN voxel in a varying run. Throws
// InputError for an invalid state.
void encode_runs(std::span<const Element> voxels, std::vector<std::uint8_t>& out);

}  // namespace holefill::volume::detail
