// The native .hfv volume file; the layout is specified in docs/hfv-format.md.
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "volume/detail/rle.h"
#include "volume/volume.h"

namespace holefill::volume {

namespace {

using detail::RunHeader;
using detail::RunKind;

constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'H', 'F', 'V', '\r', '\n', 0x1A, '\n'};
constexpr std::uint32_t kVersion = 2;         // written when the volume has evidence masks
constexpr std::uint32_t kVersionNoMasks = 1;  // written otherwise, so older readers read it
constexpr std::size_t kHeaderBytes = 68;
constexpr std::size_t kTrailerBytes = 4;

// Element layout bits: which fields an element body holds, in this order.
constexpr std::uint32_t kFieldDistance = 1;  // int16
constexpr std::uint32_t kFieldWeight = 2;    // uint16
constexpr std::uint32_t kFieldNormal = 4;    // 3 x int8
constexpr std::uint32_t kKnownFields = kFieldDistance | kFieldWeight | kFieldNormal;

std::size_t body_bytes_of(std::uint32_t fields) {
  return ((fields & kFieldDistance) ? 2 : 0) + ((fields & kFieldWeight) ? 2 : 0) + ((fields & kFieldNormal) ? 3 : 0);
}

// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), as zlib and PNG use.
class Crc32 {
 public:
  Crc32() {
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      table_[i] = c;
    }
  }
  std::uint32_t operator()(const std::uint8_t* p, std::size_t n) const { return update(0, p, n); }
  // The CRC of the bytes before, with these appended (update(0, ..) starts).
  std::uint32_t update(std::uint32_t crc, const std::uint8_t* p, std::size_t n) const {
    std::uint32_t c = crc ^ 0xFFFFFFFFu;
    for (std::size_t i = 0; i < n; ++i) c = table_[(c ^ p[i]) & 0xFF] ^ (c >> 8);
    return c ^ 0xFFFFFFFFu;
  }

 private:
  std::array<std::uint32_t, 256> table_{};
};

const Crc32& crc32() {
  static const Crc32 crc;
  return crc;
}

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_u64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_f64(std::vector<std::uint8_t>& out, double v) { put_u64(out, std::bit_cast<std::uint64_t>(v)); }

std::uint32_t get_u32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 | std::uint32_t{p[3]} << 24;
}
std::uint64_t get_u64(const std::uint8_t* p) { return std::uint64_t{get_u32(p)} | std::uint64_t{get_u32(p + 4)} << 32; }
double get_f64(const std::uint8_t* p) { return std::bit_cast<double>(get_u64(p)); }

// Writes an element body of the file's layout.
void put_file_body(std::vector<std::uint8_t>& out, const std::uint8_t* full, std::uint32_t fields) {
  if (fields & kFieldDistance) out.insert(out.end(), full, full + 2);
  if (fields & kFieldWeight) out.insert(out.end(), full + 2, full + 4);
  if (fields & kFieldNormal) out.insert(out.end(), full + 4, full + 7);
}

Element get_file_body(const std::uint8_t* p, std::uint32_t fields) {
  std::uint8_t full[detail::kBodyBytes] = {};
  if (fields & kFieldDistance) {
    std::memcpy(full, p, 2);
    p += 2;
  }
  if (fields & kFieldWeight) {
    std::memcpy(full + 2, p, 2);
    p += 2;
  }
  if (fields & kFieldNormal) std::memcpy(full + 4, p, 3);
  return detail::get_body(full);
}

// The mask kinds of a version 2 file.
constexpr std::uint32_t kMaskWeak = 1;
constexpr std::uint32_t kMaskUnseenBeforeFill = 2;
constexpr std::uint32_t kMaxMasks = 2;

const char* mask_name(std::uint32_t kind) { return kind == kMaskWeak ? "weak-evidence" : "unseen-before-fill"; }

// The element layout of `volume`'s lines in a file: distance and weight,
// and normals only when some voxel has one (VRIP volumes have none: that
// keeps a file without normals at 4 bytes per varying SEEN voxel).
std::uint32_t file_fields(const Volume& volume) {
  const Dims d = volume.dims();
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      if (!(volume.encoded_line(y, z).state_mask() & state_bit(State::kSeen))) continue;
      volume.read_line(y, z, line);
      for (const Element& e : line)
        if (e.has_normal()) return kFieldDistance | kFieldWeight | kFieldNormal;
    }
  return kFieldDistance | kFieldWeight;
}

// Calls visit(header bytes, bodies, body pointer) for each run of line
// (y, z) of `volume` (bodies in the in-memory layout).
template <class Visit>
void for_each_line_run(const Volume& volume, int y, int z, Visit&& visit) {
  const auto bytes = volume.encoded_line(y, z).bytes();
  const std::uint8_t* p = bytes.data();
  const std::uint8_t* end = p + bytes.size();
  RunHeader h;
  while (p < end) {
    const std::size_t used = detail::get_header(p, end, &h);
    const std::size_t bodies = detail::payload_bytes(h, 1);
    visit(std::span<const std::uint8_t>(p, used), bodies, p + used);
    p += used + bodies * detail::kBodyBytes;
  }
}

// Bytes of `volume`'s scanlines in a file of element layout `fields`
// (each line's varint length and its runs).
std::uint64_t scanline_bytes(const Volume& volume, std::uint32_t fields) {
  const Dims d = volume.dims();
  const std::size_t body_bytes = body_bytes_of(fields);
  std::uint64_t total = 0;
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      std::uint64_t n = 0;
      for_each_line_run(volume, y, z,
                        [&](std::span<const std::uint8_t> header, std::size_t bodies, const std::uint8_t*) {
                          n += header.size() + bodies * body_bytes;
                        });
      std::uint64_t varint = 1;
      for (std::uint64_t v = n; v >= 0x80; v >>= 7) ++varint;
      total += varint + n;
    }
  return total;
}

// Streams `volume`'s scanlines, in the file's layout `fields`, to emit(bytes)
// in pieces of about a megabyte.
template <class Emit>
void emit_scanlines(const Volume& volume, std::uint32_t fields, Emit&& emit) {
  const Dims d = volume.dims();
  constexpr std::size_t kFlushBytes = 1 << 20;
  std::vector<std::uint8_t> buffer, runs;
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      runs.clear();
      for_each_line_run(volume, y, z,
                        [&](std::span<const std::uint8_t> header, std::size_t bodies, const std::uint8_t* body) {
                          runs.insert(runs.end(), header.begin(), header.end());
                          for (std::size_t k = 0; k < bodies; ++k, body += detail::kBodyBytes)
                            put_file_body(runs, body, fields);
                        });
      detail::put_varint(buffer, static_cast<std::uint32_t>(runs.size()));
      buffer.insert(buffer.end(), runs.begin(), runs.end());
      if (buffer.size() >= kFlushBytes) {
        emit(buffer);
        buffer.clear();
      }
    }
  emit(buffer);
}

// Reads dims.y * dims.z scanlines of element layout `fields` from [p, end)
// into `volume`, advancing p past them. `what` prefixes every message
// ("" for the volume, "weak-evidence mask: " for a mask); a mask (is_mask)
// may hold no SEEN run. fail(message) throws.
template <class Fail>
void read_scanlines(const std::uint8_t*& p, const std::uint8_t* const body_end, std::uint32_t fields, bool is_mask,
                    const std::string& what, Volume& volume, Fail&& fail) {
  const Dims dims = volume.dims();
  const std::size_t file_body_bytes = body_bytes_of(fields);
  // Lines are rebuilt from their runs (EncodedLine::encode of runs), never
  // expanded voxel by voxel, so the cost grows with the file's runs, not
  // with the voxels it declares.
  std::vector<EncodedLine::Run> runs;
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y) {
      auto where = [&] { return what + "line y=" + std::to_string(y) + " z=" + std::to_string(z) + ": "; };
      std::uint64_t line_bytes = 0;
      const std::size_t used = detail::get_varint(p, body_end, &line_bytes);
      if (used == 0) fail(where() + "truncated or bad line length");
      p += used;
      if (line_bytes > static_cast<std::uint64_t>(body_end - p))
        fail(where() + "length " + std::to_string(line_bytes) + " bytes runs past the end of the file");
      const std::uint8_t* q = p;
      const std::uint8_t* const end = p + line_bytes;
      std::int64_t x = 0;
      int run = 0;
      RunHeader h;
      runs.clear();
      while (q < end) {
        const std::size_t hu = detail::get_header(q, end, &h);
        if (hu == 0) fail(where() + "run " + std::to_string(run) + ": truncated or bad run header");
        q += hu;
        if (x + h.length > dims.x)
          fail(where() + "run lengths add to " + std::to_string(x + h.length) + " (or more), expected " +
               std::to_string(dims.x));
        if (is_mask && (h.kind == RunKind::kSeenConstant || h.kind == RunKind::kSeenVarying))
          fail(where() + "run " + std::to_string(run) + ": a SEEN run in a mask");
        const std::size_t payload = detail::payload_bytes(h, file_body_bytes);
        if (payload > static_cast<std::size_t>(end - q))
          fail(where() + "run " + std::to_string(run) + ": element data runs past the end of the line");
        switch (h.kind) {
          case RunKind::kEmpty: runs.push_back({Element::empty(), h.length}); break;
          case RunKind::kUnseen: runs.push_back({Element::unseen(), h.length}); break;
          case RunKind::kSeenConstant: runs.push_back({get_file_body(q, fields), h.length}); break;
          case RunKind::kSeenVarying:
            for (std::uint32_t k = 0; k < h.length; ++k)
              runs.push_back({get_file_body(q + k * file_body_bytes, fields), 1});
            break;
        }
        q += payload;
        x += h.length;
        ++run;
      }
      if (x != dims.x)
        fail(where() + "run lengths add to " + std::to_string(x) + ", expected " + std::to_string(dims.x));
      // Re-encoding makes the lines canonical whatever the writer did.
      EncodedLine line = EncodedLine::encode(runs);
      volume.exchange_line(y, z, line);
      p = end;
    }
}

}  // namespace

void write_volume(const Volume& volume, const std::filesystem::path& path) {
  const Dims d = volume.dims();
  const std::uint32_t fields = file_fields(volume);
  const Evidence& evidence = volume.evidence();
  std::vector<std::pair<std::uint32_t, const Volume*>> masks;
  if (evidence.weak) masks.emplace_back(kMaskWeak, &*evidence.weak);
  if (evidence.unseen_before_fill) masks.emplace_back(kMaskUnseenBeforeFill, &*evidence.unseen_before_fill);

  std::vector<std::uint8_t> header(kMagic.begin(), kMagic.end());
  put_u32(header, evidence.empty() ? kVersionNoMasks : kVersion);
  put_u32(header, fields);
  put_u32(header, static_cast<std::uint32_t>(d.x));
  put_u32(header, static_cast<std::uint32_t>(d.y));
  put_u32(header, static_cast<std::uint32_t>(d.z));
  put_f64(header, volume.voxel_size_m());
  for (double o : volume.origin_m()) put_f64(header, o);
  // Two passes, so that the file is streamed (memory of one buffer, not of
  // the whole file): the first sizes the scanlines for the header, the
  // second writes them, the checksum following along.
  put_u64(header, scanline_bytes(volume, fields));

  write_file_atomically(path, [&](std::ostream& out) {
    std::uint32_t crc = 0;
    auto emit = [&](const std::vector<std::uint8_t>& bytes) {
      crc = crc32().update(crc, bytes.data(), bytes.size());
      out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    };
    emit(header);
    emit_scanlines(volume, fields, emit);
    if (!evidence.empty()) {
      std::vector<std::uint8_t> count;
      put_u32(count, static_cast<std::uint32_t>(masks.size()));
      put_f64(count, evidence.scan_disagreement_m);
      put_f64(count, evidence.scan_spacing_m);
      emit(count);
      for (const auto& [kind, mask] : masks) {
        std::vector<std::uint8_t> mask_header;
        put_u32(mask_header, kind);
        put_u64(mask_header, scanline_bytes(*mask, 0));
        emit(mask_header);
        emit_scanlines(*mask, 0, emit);
      }
    }
    std::vector<std::uint8_t> trailer;
    put_u32(trailer, crc);
    out.write(reinterpret_cast<const char*>(trailer.data()), static_cast<std::streamsize>(trailer.size()));
  });
}

Volume read_volume(const std::filesystem::path& path) {
  if (is_vri_path(path)) return read_vri(path);
  const std::vector<char> raw = read_file_bytes(path);
  const std::string name = path.string();
  auto fail = [&](const std::string& what) -> void { throw InputError(name + ": " + what); };
  const auto* data = reinterpret_cast<const std::uint8_t*>(raw.data());
  const std::size_t size = raw.size();

  if (size < kMagic.size() || std::memcmp(data, kMagic.data(), kMagic.size()) != 0)
    fail("not a holefill volume (.hfv): bad magic");
  if (size < kHeaderBytes + kTrailerBytes)
    fail("truncated: " + std::to_string(size) + " bytes, a header needs " +
         std::to_string(kHeaderBytes + kTrailerBytes));
  const std::uint32_t version = get_u32(data + 8);
  if (version != kVersion && version != kVersionNoMasks)
    fail("unsupported version " + std::to_string(version) + " (this reader knows " + std::to_string(kVersionNoMasks) +
         " and " + std::to_string(kVersion) + ")");
  const std::uint64_t body_size = get_u64(data + 60);
  // Version 1 ends with the scanlines; version 2 has at least the evidence's
  // mask count, scan disagreement and spacing after them.
  const std::uint64_t after = version == kVersion ? 20 : 0;
  const std::uint64_t room = size - kHeaderBytes - kTrailerBytes;
  if (body_size > room || room - body_size < after || (version == kVersionNoMasks && body_size != room))
    fail((body_size + after > room ? "truncated: header says " : "size mismatch: header says ") +
         std::to_string(body_size) + " bytes of scanlines, file holds " + std::to_string(room));
  const std::uint32_t stored_crc = get_u32(data + size - kTrailerBytes);
  const std::uint32_t crc = crc32()(data, size - kTrailerBytes);
  if (crc != stored_crc) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "checksum mismatch (stored %08x, computed %08x)", stored_crc, crc);
    fail(buf);
  }
  // A correct checksum does not make the content trustworthy (a foreign
  // writer may compute it over nonsense), so everything is still validated.
  const std::uint32_t fields = get_u32(data + 12);
  if ((fields & ~kKnownFields) != 0) fail("unsupported element layout " + std::to_string(fields));
  std::array<std::int64_t, 3> dims_raw{};
  for (int i = 0; i < 3; ++i) {
    dims_raw[i] = static_cast<std::int32_t>(get_u32(data + 16 + 4 * i));
    if (dims_raw[i] < 1 || dims_raw[i] > kMaxDimension)
      fail("header: dims[" + std::to_string(i) + "] = " + std::to_string(dims_raw[i]) + " not in [1, " +
           std::to_string(kMaxDimension) + "]");
  }
  const Dims dims{static_cast<int>(dims_raw[0]), static_cast<int>(dims_raw[1]), static_cast<int>(dims_raw[2])};
  const double voxel = get_f64(data + 28);
  std::array<double, 3> origin{};
  for (int i = 0; i < 3; ++i) origin[i] = get_f64(data + 36 + 8 * i);
  if (const std::string problem = grid_problem(dims, voxel, origin); !problem.empty()) fail("header: " + problem);
  // Every line takes at least two bytes (its length and one run), so this
  // bounds the line index by the file size before anything is allocated.
  const std::uint64_t line_count = static_cast<std::uint64_t>(dims.y) * static_cast<std::uint64_t>(dims.z);
  if (line_count * 2 > body_size)
    fail("truncated: " + std::to_string(line_count) + " scanlines cannot fit in " + std::to_string(body_size) +
         " bytes");

  Volume volume(dims, voxel, origin, Element::unseen());
  const std::uint8_t* p = data + kHeaderBytes;
  const std::uint8_t* body_end = p + body_size;
  read_scanlines(p, body_end, fields, false, "", volume, fail);
  if (p != body_end)
    fail("scanlines end at byte " + std::to_string(p - data) + ", header says " +
         std::to_string(kHeaderBytes + body_size));
  if (version == kVersionNoMasks) return volume;

  // The evidence: the mask count, the scan disagreement and spacing, then
  // per mask its kind, its size and its scanlines.
  const std::uint8_t* const file_end = data + size - kTrailerBytes;
  auto at = [&] { return "byte " + std::to_string(p - data) + ": "; };
  const std::uint32_t mask_count = get_u32(p);
  if (mask_count > kMaxMasks)
    fail(at() + "mask count " + std::to_string(mask_count) + " > " + std::to_string(kMaxMasks));
  p += 4;
  Evidence evidence{.scan_disagreement_m = get_f64(p), .scan_spacing_m = get_f64(p + 8)};
  for (const auto& [value, what] : {std::pair{evidence.scan_disagreement_m, "scan disagreement"},
                                    std::pair{evidence.scan_spacing_m, "scan spacing"}}) {
    if (!(value >= 0 && value < 1)) fail(at() + what + " " + std::to_string(value) + " m not in [0, 1) m");
    p += 8;
  }
  for (std::uint32_t m = 0; m < mask_count; ++m) {
    if (file_end - p < 12) fail(at() + "truncated: mask " + std::to_string(m) + "'s header");
    const std::uint32_t kind = get_u32(p);
    const std::uint64_t mask_size = get_u64(p + 4);
    std::optional<Volume>& slot = kind == kMaskWeak ? evidence.weak : evidence.unseen_before_fill;
    if (kind != kMaskWeak && kind != kMaskUnseenBeforeFill) fail(at() + "unknown mask kind " + std::to_string(kind));
    if (slot) fail(at() + "a second " + mask_name(kind) + " mask");
    p += 12;
    if (mask_size > static_cast<std::uint64_t>(file_end - p) || line_count * 2 > mask_size)
      fail(at() + mask_name(kind) + " mask: " + std::to_string(mask_size) + " bytes of scanlines do not fit the file");
    slot.emplace(dims, voxel, origin, Element::empty());
    body_end = p + mask_size;
    read_scanlines(p, body_end, 0, true, std::string(mask_name(kind)) + " mask: ", *slot, fail);
    if (p != body_end) fail(at() + mask_name(kind) + " mask: scanlines end before its size");
  }
  if (p != file_end) fail(at() + std::to_string(file_end - p) + " bytes after the last mask");
  volume.set_evidence(std::move(evidence));
  return volume;
}

}  // namespace holefill::volume
