// The native .hfv volume file; the layout is specified in docs/hfv-format.md.
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ostream>
#include <string>

#include "volume/detail/rle.h"
#include "volume/volume.h"

namespace holefill::volume {

namespace {

using detail::RunHeader;
using detail::RunKind;

constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'H', 'F', 'V', '\r', '\n', 0x1A, '\n'};
constexpr std::uint32_t kVersion = 1;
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

}  // namespace

void write_volume(const Volume& volume, const std::filesystem::path& path) {
  const Dims d = volume.dims();
  // Normals are left out of the file when no voxel has one (VRIP volumes):
  // that keeps a file without normals at 4 bytes per varying SEEN voxel.
  std::uint32_t fields = kFieldDistance | kFieldWeight;
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  for (int z = 0; z < d.z && !(fields & kFieldNormal); ++z)
    for (int y = 0; y < d.y; ++y) {
      if (!(volume.encoded_line(y, z).state_mask() & state_bit(State::kSeen))) continue;
      volume.read_line(y, z, line);
      bool any = false;
      for (const Element& e : line) any = any || e.has_normal();
      if (any) {
        fields |= kFieldNormal;
        break;
      }
    }

  // The file's form of line (y, z): its runs with the bodies cut to `fields`.
  auto file_line = [&](int y, int z, std::vector<std::uint8_t>& runs) {
    const auto bytes = volume.encoded_line(y, z).bytes();
    runs.clear();
    const std::uint8_t* p = bytes.data();
    const std::uint8_t* end = p + bytes.size();
    RunHeader h;
    while (p < end) {
      const std::size_t used = detail::get_header(p, end, &h);
      runs.insert(runs.end(), p, p + used);
      p += used;
      const std::size_t bodies = detail::payload_bytes(h, 1);
      for (std::size_t k = 0; k < bodies; ++k, p += detail::kBodyBytes) put_file_body(runs, p, fields);
    }
  };
  // Two passes, so that the file is streamed (memory of one buffer, not of
  // the whole file): the first sizes the scanlines for the header, the
  // second writes them, the checksum following along.
  const std::size_t body_bytes = body_bytes_of(fields);
  std::uint64_t body_size = 0;
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      std::uint64_t n = 0;
      const auto bytes = volume.encoded_line(y, z).bytes();
      const std::uint8_t* p = bytes.data();
      const std::uint8_t* end = p + bytes.size();
      RunHeader h;
      while (p < end) {
        const std::size_t used = detail::get_header(p, end, &h);
        p += used;
        const std::size_t bodies = detail::payload_bytes(h, 1);
        n += used + bodies * body_bytes;
        p += bodies * detail::kBodyBytes;
      }
      std::uint64_t varint = 1;
      for (std::uint64_t v = n; v >= 0x80; v >>= 7) ++varint;
      body_size += varint + n;
    }

  std::vector<std::uint8_t> header(kMagic.begin(), kMagic.end());
  put_u32(header, kVersion);
  put_u32(header, fields);
  put_u32(header, static_cast<std::uint32_t>(d.x));
  put_u32(header, static_cast<std::uint32_t>(d.y));
  put_u32(header, static_cast<std::uint32_t>(d.z));
  put_f64(header, volume.voxel_size_m());
  for (double o : volume.origin_m()) put_f64(header, o);
  put_u64(header, body_size);

  write_file_atomically(path, [&](std::ostream& out) {
    std::uint32_t crc = 0;
    auto emit = [&](const std::vector<std::uint8_t>& bytes) {
      crc = crc32().update(crc, bytes.data(), bytes.size());
      out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    };
    emit(header);
    constexpr std::size_t kFlushBytes = 1 << 20;
    std::vector<std::uint8_t> buffer, runs;
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y) {
        file_line(y, z, runs);
        detail::put_varint(buffer, static_cast<std::uint32_t>(runs.size()));
        buffer.insert(buffer.end(), runs.begin(), runs.end());
        if (buffer.size() >= kFlushBytes) {
          emit(buffer);
          buffer.clear();
        }
      }
    emit(buffer);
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
  if (version != kVersion)
    fail("unsupported version " + std::to_string(version) + " (this reader knows " + std::to_string(kVersion) + ")");
  const std::uint64_t body_size = get_u64(data + 60);
  if (body_size != size - kHeaderBytes - kTrailerBytes)
    fail((body_size > size - kHeaderBytes - kTrailerBytes ? "truncated: header says " : "size mismatch: header says ") +
         std::to_string(body_size) + " bytes of scanlines, file holds " +
         std::to_string(size - kHeaderBytes - kTrailerBytes));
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
  const std::size_t file_body_bytes = body_bytes_of(fields);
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

  // Lines are rebuilt from their runs (EncodedLine::encode of runs), never
  // expanded voxel by voxel, so the cost grows with the file's runs, not
  // with the voxels it declares.
  Volume volume(dims, voxel, origin, Element::unseen());
  std::vector<EncodedLine::Run> runs;
  const std::uint8_t* p = data + kHeaderBytes;
  const std::uint8_t* const body_end = p + body_size;
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y) {
      auto where = [&] { return "line y=" + std::to_string(y) + " z=" + std::to_string(z) + ": "; };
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
  if (p != body_end)
    fail("scanlines end at byte " + std::to_string(p - data) + ", header says " +
         std::to_string(kHeaderBytes + body_size));
  return volume;
}

}  // namespace holefill::volume
