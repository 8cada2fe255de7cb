// Element quantisation, the scanline encoding and the Volume container.
#include "volume/volume.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "volume/detail/rle.h"

namespace holefill::volume {

using detail::RunHeader;
using detail::RunKind;

Element Element::seen(float distance_voxels, float weight, Vec3f normal) {
  if (std::isnan(distance_voxels)) throw NumericError("Element::seen: distance is NaN");
  if (std::isnan(weight)) throw NumericError("Element::seen: weight is NaN");
  if (!std::isfinite(normal.x) || !std::isfinite(normal.y) || !std::isfinite(normal.z))
    throw NumericError("Element::seen: normal is not finite");
  Element e;
  e.state = State::kSeen;
  // Clamp in float before converting: converting an out-of-range float to an
  // integer is undefined behaviour.
  const float d = std::clamp(std::round(distance_voxels * kDistanceUnitsPerVoxel), -32768.0f, 32767.0f);
  e.distance_q = static_cast<std::int16_t>(d);
  const float w = std::clamp(std::round(weight * kWeightUnitsPerOne), 0.0f, 65535.0f);
  e.weight_q = static_cast<std::uint16_t>(w);
  const Vec3f n = normalized(normal);
  for (int i = 0; i < 3; ++i)
    e.normal_q[i] = static_cast<std::int8_t>(std::clamp(std::round(n[i] * kNormalUnits), -127.0f, 127.0f));
  return e;
}

// ---------------------------------------------------------------- encoding

namespace detail {

namespace {

// An element as one 64-bit word: Element is 8 bytes without padding, so
// equal words are equal elements (this is how runs are compared and filled
// one word at a time instead of field by field).
inline std::uint64_t word_of(const Element& e) {
  std::uint64_t w;
  std::memcpy(&w, &e, sizeof w);
  return w;
}

// The first k in [i, n) whose state differs from `state`, or n. Long EMPTY
// and UNSEEN runs dominate most lines: with SSE2, eight voxels (four unaligned
// 16-byte loads, a state byte every 8 bytes) per branch; else four.
inline std::size_t end_of_state_run(const Element* v, std::size_t i, std::size_t n, State state) {
#if defined(__SSE2__)
  const __m128i pattern = _mm_set1_epi8(static_cast<char>(state));
  auto same = [&](const char* at) {
    return _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(at)), pattern));
  };
  while (i + 8 <= n) {
    const auto* at = reinterpret_cast<const char*>(v + i);
    const int equal = same(at) & same(at + 16) & same(at + 32) & same(at + 48);
    if ((equal & 0x0101) != 0x0101) break;  // bytes 0 and 8: the two states of each load
    i += 8;
  }
#endif
  while (i + 4 <= n &&
         !((v[i].state != state) | (v[i + 1].state != state) | (v[i + 2].state != state) | (v[i + 3].state != state)))
    i += 4;
  while (i < n && v[i].state == state) ++i;
  return i;
}

std::vector<Element>& thread_local_singles() {
  thread_local std::vector<Element> singles;
  return singles;
}

}  // namespace

void encode_runs(std::span<const Element> voxels, std::vector<std::uint8_t>& out) {
  out.clear();
  const std::size_t n = voxels.size();
  const Element* v = voxels.data();
  std::size_t i = 0;
  auto check_state = [&](std::size_t k) {
    if (static_cast<std::uint8_t>(v[k].state) > 2)
      throw InputError("voxel x=" + std::to_string(k) + ": state " + std::to_string(static_cast<int>(v[k].state)) +
                       " is not EMPTY (0), UNSEEN (1) or SEEN (2)");
  };
  while (i < n) {
    check_state(i);
    const Element& e = v[i];
    std::size_t j = i + 1;
    if (e.state != State::kSeen) {
      j = end_of_state_run(v, j, n, e.state);
      put_header(out, e.state == State::kEmpty ? RunKind::kEmpty : RunKind::kUnseen, static_cast<std::uint32_t>(j - i));
    } else {
      const std::uint64_t w = word_of(e);
      while (j < n && word_of(v[j]) == w) ++j;
      if (j - i >= 2) {
        put_header(out, RunKind::kSeenConstant, static_cast<std::uint32_t>(j - i));
        const std::size_t at = out.size();
        out.resize(at + kBodyBytes);
        put_body(out.data() + at, e);
      } else {
        // A varying run extends over SEEN voxels until one starts a pair of
        // equal elements (cheaper as a constant run) or a non-SEEN voxel.
        j = i + 1;
        while (j < n) {
          check_state(j);
          if (v[j].state != State::kSeen) break;
          if (j + 1 < n && word_of(v[j + 1]) == word_of(v[j])) break;
          ++j;
        }
        put_header(out, RunKind::kSeenVarying, static_cast<std::uint32_t>(j - i));
        std::size_t at = out.size();
        out.resize(at + kBodyBytes * (j - i));
        for (std::size_t k = i; k < j; ++k, at += kBodyBytes) put_body(out.data() + at, v[k]);
      }
    }
    i = j;
  }
}

}  // namespace detail

// ------------------------------------------------------------- EncodedLine

namespace {

// Fills n elements with `e` one 64-bit word at a time (a plain fill_n of
// the struct stores it field by field).
void fill_elements(Element* dst, std::uint32_t n, const Element& e) {
  std::uint64_t w;
  std::memcpy(&w, &e, sizeof w);
  for (std::uint32_t k = 0; k < n; ++k) std::memcpy(static_cast<void*>(dst + k), &w, sizeof w);
}

// Calls visit(header, payload) for each run of the encoded bytes
// [p, end), in order; payload points at the run's element bodies (none for
// EMPTY and UNSEEN runs). Every walk over a line's runs goes through here.
template <class Visit>
void for_each_run(const std::uint8_t* p, const std::uint8_t* end, Visit&& visit) {
  RunHeader h;
  while (p < end) {
    p += detail::get_header(p, end, &h);
    visit(h, p);
    p += detail::payload_bytes(h, detail::kBodyBytes);
  }
}

}  // namespace

EncodedLine::EncodedLine(const EncodedLine& other) { assign(other.bytes()); }

EncodedLine::EncodedLine(EncodedLine&& other) noexcept : size_(other.size_), capacity_(other.capacity_) {
  if (capacity_) {
    heap_ = other.heap_;
  } else {
    std::memcpy(inline_, other.inline_, kInlineBytes);
  }
  other.size_ = 0;
  other.capacity_ = 0;
}

EncodedLine& EncodedLine::operator=(const EncodedLine& other) {
  if (this != &other) assign(other.bytes());
  return *this;
}

EncodedLine& EncodedLine::operator=(EncodedLine&& other) noexcept {
  if (this != &other) {
    if (capacity_) delete[] heap_;
    size_ = other.size_;
    capacity_ = other.capacity_;
    if (capacity_) {
      heap_ = other.heap_;
    } else {
      std::memcpy(inline_, other.inline_, kInlineBytes);
    }
    other.size_ = 0;
    other.capacity_ = 0;
  }
  return *this;
}

EncodedLine::~EncodedLine() {
  if (capacity_) delete[] heap_;
}

void EncodedLine::assign(std::span<const std::uint8_t> bytes) {
  // Exact-size buffers: lines are written once per sweep at most, and
  // memory_bytes() should be what a line needs.
  const auto n = static_cast<std::uint32_t>(bytes.size());
  if (n <= kInlineBytes) {
    if (capacity_) delete[] heap_;
    capacity_ = 0;
    std::memcpy(inline_, bytes.data(), n);
  } else if (n != capacity_) {
    auto* fresh = new std::uint8_t[n];
    std::memcpy(fresh, bytes.data(), n);
    if (capacity_) delete[] heap_;
    heap_ = fresh;
    capacity_ = n;
  } else {
    std::memcpy(heap_, bytes.data(), n);
  }
  size_ = n;
}

EncodedLine EncodedLine::encode(std::span<const Element> voxels) {
  if (voxels.empty()) throw InputError("EncodedLine::encode: a line needs at least one voxel");
  if (voxels.size() > static_cast<std::size_t>(kMaxDimension))
    throw InputError("EncodedLine::encode: " + std::to_string(voxels.size()) + " voxels > " +
                     std::to_string(kMaxDimension));
  thread_local std::vector<std::uint8_t> scratch;
  detail::encode_runs(voxels, scratch);
  EncodedLine line;
  line.assign(scratch);
  return line;
}

EncodedLine EncodedLine::encode(std::span<const Run> runs) {
  using namespace detail;
  thread_local std::vector<std::uint8_t> out;
  out.clear();
  std::uint64_t total = 0;
  // The canonical form of encode_runs, built from runs: adjacent runs of one
  // EMPTY or UNSEEN state, or of one SEEN element, are joined; a joined SEEN
  // group of two or more voxels is a constant run, single SEEN voxels next
  // to each other share a varying run.
  std::vector<Element>& singles = thread_local_singles();
  singles.clear();
  auto flush_singles = [&] {
    if (singles.empty()) return;
    put_header(out, RunKind::kSeenVarying, static_cast<std::uint32_t>(singles.size()));
    std::size_t at = out.size();
    out.resize(at + kBodyBytes * singles.size());
    for (const Element& e : singles) {
      put_body(out.data() + at, e);
      at += kBodyBytes;
    }
    singles.clear();
  };
  auto emit = [&](const Element& e, std::uint64_t count) {
    if (e.state != State::kSeen) {
      flush_singles();
      put_header(out, e.state == State::kEmpty ? RunKind::kEmpty : RunKind::kUnseen, static_cast<std::uint32_t>(count));
    } else if (count == 1) {
      singles.push_back(e);
    } else {
      flush_singles();
      put_header(out, RunKind::kSeenConstant, static_cast<std::uint32_t>(count));
      const std::size_t at = out.size();
      out.resize(at + kBodyBytes);
      put_body(out.data() + at, e);
    }
  };
  auto same = [](const Element& a, const Element& b) {
    return a.state == b.state && (a.state != State::kSeen || word_of(a) == word_of(b));
  };
  Element pending{};
  std::uint64_t pending_count = 0;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const Run& run = runs[r];
    if (static_cast<std::uint8_t>(run.element.state) > 2)
      throw InputError("run " + std::to_string(r) + ": state " + std::to_string(static_cast<int>(run.element.state)) +
                       " is not EMPTY (0), UNSEEN (1) or SEEN (2)");
    if (run.count == 0) throw InputError("run " + std::to_string(r) + ": no voxels");
    total += run.count;
    if (total > static_cast<std::uint64_t>(kMaxDimension))
      throw InputError("EncodedLine::encode: more than " + std::to_string(kMaxDimension) + " voxels");
    if (pending_count != 0 && same(pending, run.element)) {
      pending_count += run.count;
      continue;
    }
    if (pending_count != 0) emit(pending, pending_count);
    pending = run.element;
    pending_count = run.count;
  }
  if (pending_count == 0) throw InputError("EncodedLine::encode: a line needs at least one voxel");
  emit(pending, pending_count);
  flush_singles();
  EncodedLine line;
  line.assign(out);
  return line;
}

void EncodedLine::decode(std::span<Element> out) const {
  std::size_t x = 0;
  for_each_run(data(), data() + size_, [&](const RunHeader& h, const std::uint8_t* p) {
    assert(x + h.length <= out.size());
    Element* dst = out.data() + x;
    switch (h.kind) {
      case RunKind::kEmpty: fill_elements(dst, h.length, Element::empty()); break;
      case RunKind::kUnseen: fill_elements(dst, h.length, Element::unseen()); break;
      case RunKind::kSeenConstant: fill_elements(dst, h.length, detail::get_body(p)); break;
      case RunKind::kSeenVarying:
        for (std::uint32_t k = 0; k < h.length; ++k, p += detail::kBodyBytes) dst[k] = detail::get_body(p);
        break;
    }
    x += h.length;
  });
}

Element EncodedLine::at(int x) const {
  assert(x >= 0 && x < voxel_count());
  // Walks the run headers only; the one run holding x is decoded.
  const std::uint8_t* p = data();
  const std::uint8_t* end = p + size_;
  std::int64_t start = 0;
  RunHeader h;
  while (p < end) {
    p += detail::get_header(p, end, &h);
    if (x < start + h.length) {
      switch (h.kind) {
        case RunKind::kEmpty: return Element::empty();
        case RunKind::kUnseen: return Element::unseen();
        case RunKind::kSeenConstant: return detail::get_body(p);
        case RunKind::kSeenVarying: return detail::get_body(p + (x - start) * detail::kBodyBytes);
      }
    }
    start += h.length;
    p += detail::payload_bytes(h, detail::kBodyBytes);
  }
  return Element::unseen();
}

void EncodedLine::decode_states(std::span<State> out) const {
  std::size_t x = 0;
  for_each_run(data(), data() + size_, [&](const RunHeader& h, const std::uint8_t*) {
    assert(x + h.length <= out.size());
    std::fill_n(out.data() + x, h.length, detail::state_of(h.kind));
    x += h.length;
  });
}

void EncodedLine::decode_seen(std::span<State> states, std::span<Element> seen,
                              std::vector<std::array<int, 2>>& seen_spans) const {
  seen_spans.clear();
  int x = 0;
  for_each_run(data(), data() + size_, [&](const RunHeader& h, const std::uint8_t* p) {
    const int n = static_cast<int>(h.length);
    assert(static_cast<std::size_t>(x + n) <= states.size() && static_cast<std::size_t>(x + n) <= seen.size());
    const State state = detail::state_of(h.kind);
    std::fill_n(states.data() + x, n, state);
    if (h.kind == RunKind::kSeenConstant) {
      fill_elements(seen.data() + x, static_cast<std::uint32_t>(n), detail::get_body(p));
    } else if (h.kind == RunKind::kSeenVarying) {
      for (int k = 0; k < n; ++k, p += detail::kBodyBytes) seen[x + k] = detail::get_body(p);
    }
    if (state == State::kSeen) {
      if (!seen_spans.empty() && seen_spans.back()[1] == x) {
        seen_spans.back()[1] = x + n;  // a constant SEEN run next to a varying one
      } else {
        seen_spans.push_back({x, x + n});
      }
    }
    x += n;
  });
}

void EncodedLine::side_runs(std::vector<SideRun>& out) const {
  const std::size_t first = out.size();
  auto add = [&](std::int32_t begin, Side side) {
    if (out.size() == first || out.back().side != side) out.push_back({begin, side});
  };
  std::int32_t x = 0;
  for_each_run(data(), data() + size_, [&](const RunHeader& h, const std::uint8_t* p) {
    switch (h.kind) {
      case RunKind::kEmpty: add(x, Side::kEmpty); break;
      case RunKind::kUnseen: add(x, Side::kUnseen); break;
      case RunKind::kSeenConstant: add(x, detail::get_body(p).distance_q > 0 ? Side::kFront : Side::kBehind); break;
      case RunKind::kSeenVarying:
        for (std::uint32_t k = 0; k < h.length; ++k, p += detail::kBodyBytes)
          add(x + static_cast<std::int32_t>(k), detail::get_body(p).distance_q > 0 ? Side::kFront : Side::kBehind);
        break;
    }
    x += static_cast<std::int32_t>(h.length);
  });
}

int EncodedLine::voxel_count() const {
  std::int64_t n = 0;
  for_each_run(data(), data() + size_, [&](const RunHeader& h, const std::uint8_t*) { n += h.length; });
  return static_cast<int>(n);
}

int EncodedLine::run_count() const {
  int n = 0;
  for_each_run(data(), data() + size_, [&](const RunHeader&, const std::uint8_t*) { ++n; });
  return n;
}

std::uint8_t EncodedLine::state_mask() const {
  std::uint8_t mask = 0;
  for_each_run(data(), data() + size_,
               [&](const RunHeader& h, const std::uint8_t*) { mask |= state_bit(detail::state_of(h.kind)); });
  return mask;
}

bool EncodedLine::is_constant(Element* value) const {
  const std::uint8_t* p = data();
  const std::uint8_t* end = p + size_;
  RunHeader h;
  const std::size_t used = detail::get_header(p, end, &h);
  if (used == 0) return false;
  const std::size_t payload = h.kind == RunKind::kSeenConstant ? detail::kBodyBytes : 0;
  if (h.kind == RunKind::kSeenVarying && h.length == 1) {
    if (used + detail::kBodyBytes != size_) return false;
    if (value) *value = detail::get_body(p + used);
    return true;
  }
  if (h.kind == RunKind::kSeenVarying || used + payload != size_) return false;
  if (value) {
    switch (h.kind) {
      case RunKind::kEmpty: *value = Element::empty(); break;
      case RunKind::kUnseen: *value = Element::unseen(); break;
      default: *value = detail::get_body(p + used); break;
    }
  }
  return true;
}

bool operator==(const EncodedLine& a, const EncodedLine& b) {
  return a.size_ == b.size_ && std::memcmp(a.data(), b.data(), a.size_) == 0;
}

// ------------------------------------------------------------------ Volume

std::string grid_problem(Dims dims, double voxel_size_m, std::array<double, 3> origin_m) {
  auto bad_dim = [](int d) { return d < 1 || d > kMaxDimension; };
  if (bad_dim(dims.x) || bad_dim(dims.y) || bad_dim(dims.z))
    return "dims " + std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" + std::to_string(dims.z) +
           ": each must be in [1, " + std::to_string(kMaxDimension) + "]";
  char text[320];
  if (!(voxel_size_m >= kMinVoxelSizeM && voxel_size_m <= kMaxVoxelSizeM)) {
    std::snprintf(text, sizeof text, "voxel size %g m not in [%g, %g] m", voxel_size_m, kMinVoxelSizeM, kMaxVoxelSizeM);
    return text;
  }
  const std::array<int, 3> extent = {dims.x, dims.y, dims.z};
  for (int a = 0; a < 3; ++a) {
    const double reach = std::max(std::fabs(origin_m[a]), std::fabs(origin_m[a] + extent[a] * voxel_size_m));
    if (!std::isfinite(origin_m[a]) || !(reach <= kMaxReachVoxels * voxel_size_m)) {
      std::snprintf(text, sizeof text,
                    "origin[%d] = %g m: the grid reaches %g m from 0, farther than %g voxels of %g m "
                    "(single-precision vertices could not resolve the voxel there)",
                    a, origin_m[a], reach, kMaxReachVoxels, voxel_size_m);
      return text;
    }
  }
  return {};
}

Volume::Volume(Dims dims, double voxel_size_m, std::array<double, 3> origin_m, Element fill)
    : dims_(dims), voxel_size_m_(voxel_size_m), origin_m_(origin_m) {
  if (const std::string problem = grid_problem(dims, voxel_size_m, origin_m); !problem.empty())
    throw InputError("volume: " + problem);
  const std::vector<Element> line(static_cast<std::size_t>(dims.x), fill);
  const EncodedLine encoded = EncodedLine::encode(line);
  lines_.assign(static_cast<std::size_t>(dims.y) * static_cast<std::size_t>(dims.z), encoded);
}

std::size_t Volume::line_index(int y, int z) const {
  if (y < 0 || y >= dims_.y || z < 0 || z >= dims_.z)
    throw InputError("volume line y=" + std::to_string(y) + " z=" + std::to_string(z) + " is outside dims " +
                     std::to_string(dims_.x) + "x" + std::to_string(dims_.y) + "x" + std::to_string(dims_.z));
  return static_cast<std::size_t>(y) + static_cast<std::size_t>(dims_.y) * static_cast<std::size_t>(z);
}

void Volume::read_line(int y, int z, std::span<Element> out) const {
  const std::size_t i = line_index(y, z);
  if (out.size() < static_cast<std::size_t>(dims_.x))
    throw InputError("read_line: span of " + std::to_string(out.size()) + " elements < dims.x " +
                     std::to_string(dims_.x));
  lines_[i].decode(out);
}

void Volume::write_line(int y, int z, std::span<const Element> in) {
  const std::size_t i = line_index(y, z);
  if (in.size() < static_cast<std::size_t>(dims_.x))
    throw InputError("write_line: span of " + std::to_string(in.size()) + " elements < dims.x " +
                     std::to_string(dims_.x));
  try {
    lines_[i] = EncodedLine::encode(in.first(static_cast<std::size_t>(dims_.x)));
  } catch (const InputError& e) {
    throw InputError("write_line y=" + std::to_string(y) + " z=" + std::to_string(z) + ": " + e.what());
  }
}

bool Volume::line_is_constant(int y, int z, Element* value) const {
  return lines_[line_index(y, z)].is_constant(value);
}

const EncodedLine& Volume::encoded_line(int y, int z) const { return lines_[line_index(y, z)]; }

void Volume::exchange_line(int y, int z, EncodedLine& line) {
  const std::size_t i = line_index(y, z);
  const int n = line.voxel_count();
  if (n != dims_.x)
    throw InputError("exchange_line y=" + std::to_string(y) + " z=" + std::to_string(z) + ": line of " +
                     std::to_string(n) + " voxels, expected " + std::to_string(dims_.x));
  std::swap(lines_[i], line);
}

std::size_t Volume::memory_bytes() const {
  std::size_t bytes = sizeof(Volume) + (lines_.capacity() - lines_.size()) * sizeof(EncodedLine);
  for (const EncodedLine& line : lines_) bytes += line.memory_bytes();
  return bytes;
}

const Evidence& Volume::evidence() const {
  static const Evidence kNone{};
  return evidence_ ? *evidence_ : kNone;
}

void Volume::set_evidence(Evidence evidence) {
  auto check = [&](const std::optional<Volume>& mask, const char* what) {
    if (!mask) return;
    if (mask->dims() != dims_)
      throw InputError(std::string("evidence: the ") + what + " mask's dims differ from the volume's");
    for (const EncodedLine& line : mask->lines_)
      if (line.state_mask() & state_bit(State::kSeen))
        throw InputError(std::string("evidence: the ") + what + " mask holds SEEN voxels");
  };
  check(evidence.weak, "weak-evidence");
  check(evidence.unseen_before_fill, "unseen-before-fill");
  for (const auto& [value, what] : {std::pair{evidence.scan_disagreement_m, "scan disagreement"},
                                    std::pair{evidence.scan_spacing_m, "scan spacing"}})
    if (!(value >= 0 && value < 1))
      throw InputError(std::string("evidence: ") + what + " " + std::to_string(value) + " m not in [0, 1) m");
  if (evidence.empty())
    evidence_.reset();
  else
    evidence_ = std::make_shared<const Evidence>(std::move(evidence));
}

Volume grown_grid(const Volume& volume, std::array<int, 3> low, std::array<int, 3> high, Element pad) {
  const Dims d = volume.dims();
  const Dims grown{d.x + low[0] + high[0], d.y + low[1] + high[1], d.z + low[2] + high[2]};
  const double h = volume.voxel_size_m();
  const auto origin = volume.origin_m();
  Volume out(grown, h, {origin[0] - low[0] * h, origin[1] - low[1] * h, origin[2] - low[2] * h}, pad);
  std::vector<Element> old_line(static_cast<std::size_t>(d.x)), line(static_cast<std::size_t>(grown.x), pad);
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      if (low[0] == 0 && high[0] == 0) {
        EncodedLine copy = volume.encoded_line(y, z);
        out.exchange_line(y + low[1], z + low[2], copy);
        continue;
      }
      volume.read_line(y, z, old_line);
      std::copy(old_line.begin(), old_line.end(), line.begin() + low[0]);
      out.write_line(y + low[1], z + low[2], line);
    }
  const Evidence& evidence = volume.evidence();
  if (!evidence.empty()) {
    Evidence padded{.scan_disagreement_m = evidence.scan_disagreement_m, .scan_spacing_m = evidence.scan_spacing_m};
    if (evidence.weak) padded.weak = grown_grid(*evidence.weak, low, high, Element::empty());
    if (evidence.unseen_before_fill)
      padded.unseen_before_fill = grown_grid(*evidence.unseen_before_fill, low, high, Element::unseen());
    out.set_evidence(std::move(padded));
  }
  return out;
}

namespace {

// Appends the runs of voxels [first, last) of `line` to `out` (a varying
// run's voxels one run each). O(runs + SEEN voxels of varying runs).
void append_runs(const EncodedLine& line, int first, int last, std::vector<EncodedLine::Run>& out) {
  const auto bytes = line.bytes();
  int x = 0;
  for_each_run(bytes.data(), bytes.data() + bytes.size(), [&](const RunHeader& h, const std::uint8_t* p) {
    const int begin = std::max(x, first), end = std::min(x + static_cast<int>(h.length), last);
    if (begin < end) {
      switch (h.kind) {
        case RunKind::kEmpty: out.push_back({Element::empty(), static_cast<std::uint32_t>(end - begin)}); break;
        case RunKind::kUnseen: out.push_back({Element::unseen(), static_cast<std::uint32_t>(end - begin)}); break;
        case RunKind::kSeenConstant:
          out.push_back({detail::get_body(p), static_cast<std::uint32_t>(end - begin)});
          break;
        case RunKind::kSeenVarying:
          for (int i = begin; i < end; ++i) out.push_back({detail::get_body(p + (i - x) * detail::kBodyBytes), 1});
          break;
      }
    }
    x += static_cast<int>(h.length);
  });
}

}  // namespace

void paste(Volume& into, const Volume& part, std::array<int, 3> at, int z_first, int z_last) {
  const Dims d = into.dims(), p = part.dims();
  if (part.voxel_size_m() != into.voxel_size_m())
    throw InputError("paste: voxel sizes differ (" + std::to_string(part.voxel_size_m()) + " m into " +
                     std::to_string(into.voxel_size_m()) + " m)");
  const std::array<int, 3> size{p.x, p.y, p.z}, room{d.x, d.y, d.z};
  for (int a = 0; a < 3; ++a)
    if (at[a] < 0 || at[a] + size[a] > room[a])
      throw InputError("paste: a " + std::to_string(p.x) + " x " + std::to_string(p.y) + " x " + std::to_string(p.z) +
                       " part at " + std::to_string(at[0]) + ", " + std::to_string(at[1]) + ", " +
                       std::to_string(at[2]) + " does not fit a " + std::to_string(d.x) + " x " + std::to_string(d.y) +
                       " x " + std::to_string(d.z) + " volume along " + "xyz"[a]);
  std::vector<EncodedLine::Run> runs;
  if (z_last < 0) z_last = p.z - 1;
  for (int z = std::max(0, z_first); z <= std::min(z_last, p.z - 1); ++z)
    for (int y = 0; y < p.y; ++y) {
      EncodedLine line;
      if (p.x == d.x) {
        line = part.encoded_line(y, z);
      } else {
        // The line's runs before the part, the part's, and those after it.
        const EncodedLine& old = into.encoded_line(y + at[1], z + at[2]);
        runs.clear();
        append_runs(old, 0, at[0], runs);
        append_runs(part.encoded_line(y, z), 0, p.x, runs);
        append_runs(old, at[0] + p.x, d.x, runs);
        line = EncodedLine::encode(runs);
      }
      into.exchange_line(y + at[1], z + at[2], line);
    }
}

VolumeStats volume_stats(const Volume& volume) {
  VolumeStats stats;
  const Dims d = volume.dims();
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      const auto bytes = volume.encoded_line(y, z).bytes();
      for_each_run(bytes.data(), bytes.data() + bytes.size(), [&](const RunHeader& h, const std::uint8_t*) {
        ++stats.runs;
        switch (detail::state_of(h.kind)) {
          case State::kEmpty: stats.empty += h.length; break;
          case State::kUnseen: stats.unseen += h.length; break;
          case State::kSeen: stats.seen += h.length; break;
        }
      });
    }
  stats.memory_bytes = volume.memory_bytes();
  return stats;
}

}  // namespace holefill::volume
