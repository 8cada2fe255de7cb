// VRIP's run-length volume (.vri), read into a Volume. The layout and the
// mapping of VRIP's value and weight are described in docs/formats.md.
//
// Hostile input is the normal case (the reader is fuzzed): the header is
// checked against the file size before anything is allocated, every read is
// bounds-checked, and every error names the byte offset at fault.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "volume/volume.h"

namespace holefill::volume {

namespace {

constexpr std::size_t kHeaderBytes = 44;
constexpr std::uint16_t kEndOfLine = 0xFFFF;
constexpr std::uint16_t kVaryingBit = 0x8000;
constexpr std::uint16_t kFalseDataBit = 0x8000;  // weight flag: set only by hole filling
constexpr std::int32_t kAxisZ = 2;               // the only layout VRIP writes: scanlines along x
// Bytes a line needs at least: one run code, one element, the end code.
constexpr std::uint64_t kMinLineBytes = 2 + 4 + 2;

std::uint16_t get_u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] << 8 | p[1]); }
std::uint32_t get_u32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 | std::uint32_t{p[3]};
}
std::int32_t get_i32(const std::uint8_t* p) { return static_cast<std::int32_t>(get_u32(p)); }
float get_f32(const std::uint8_t* p) {
  const std::uint32_t bits = get_u32(p);
  float f = 0;
  static_assert(sizeof f == sizeof bits);
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

class VriParser {
 public:
  VriParser(std::span<const char> bytes, std::string_view name, const VriOptions& options)
      : data_(reinterpret_cast<const std::uint8_t*>(bytes.data())),
        size_(bytes.size()),
        name_(name),
        options_(options) {}

  Volume parse() {
    if (size_ < kHeaderBytes)
      fail(0, "truncated header: " + std::to_string(size_) + " bytes, a .vri header needs " +
                  std::to_string(kHeaderBytes));
    std::array<std::int64_t, 3> dims{};
    constexpr std::array<const char*, 3> kDimNames{"xdim", "ydim", "zdim"};
    for (int i = 0; i < 3; ++i) {
      dims[i] = get_i32(data_ + 4 * i);
      if (dims[i] < 1 || dims[i] > kMaxDimension)
        fail(4 * i, std::string("header: ") + kDimNames[i] + " " + std::to_string(dims[i]) + " not in [1, " +
                        std::to_string(kMaxDimension) + "]");
    }
    const std::int32_t axis = get_i32(data_ + 12);
    if (axis != kAxisZ)
      fail(12, "header: axis " + std::to_string(axis) + " not supported (only 2: scanlines along x, z outer)");
    const std::int32_t flip = get_i32(data_ + 16);
    if (flip != 0) fail(16, "header: flip " + std::to_string(flip) + " not supported (only 0)");
    std::array<double, 3> origin{};
    for (int i = 0; i < 3; ++i) {
      origin[i] = get_f32(data_ + 20 + 4 * i);
      if (!std::isfinite(origin[i])) fail(20 + 4 * i, "header: origin[" + std::to_string(i) + "] not finite");
    }
    const double resolution = get_f32(data_ + 32);
    if (!std::isfinite(resolution) || !(resolution > 0))
      fail(32, "header: resolution " + std::to_string(resolution) + " m not finite and positive");
    const std::int64_t run_bytes = get_i32(data_ + 36);
    const std::int64_t element_bytes_max = get_i32(data_ + 40);
    const std::uint64_t body = size_ - kHeaderBytes;
    const std::uint64_t lines = static_cast<std::uint64_t>(dims[1]) * static_cast<std::uint64_t>(dims[2]);
    // Bounds the allocation (one line index entry per (y, z)) by the file.
    if (lines > body / kMinLineBytes)
      fail(4, "header: " + std::to_string(dims[1]) + " x " + std::to_string(dims[2]) + " scanlines cannot fit in the " +
                  std::to_string(body) + " bytes after the header (each needs at least " +
                  std::to_string(kMinLineBytes) + ")");
    if (run_bytes < static_cast<std::int64_t>(4 * lines) || static_cast<std::uint64_t>(run_bytes) > body)
      fail(36, "header: run-code bytes " + std::to_string(run_bytes) + " not in [" + std::to_string(4 * lines) + ", " +
                   std::to_string(body) + "] (two codes per scanline at least, at most the file)");
    if (element_bytes_max < 0) fail(40, "header: element bytes " + std::to_string(element_bytes_max) + " negative");

    const Dims d{static_cast<int>(dims[0]), static_cast<int>(dims[1]), static_cast<int>(dims[2])};
    if (!std::isfinite(options_.ramp_width_m) || options_.ramp_width_m < 0)
      throw InputError(name_ + ": ramp width " + std::to_string(options_.ramp_width_m) +
                       " m not finite and >= 0 (0 = the default)");
    ramp_width_voxels_ = options_.ramp_width_m > 0 ? options_.ramp_width_m / resolution : kDefaultRampWidthVoxels;
    if (!std::isfinite(ramp_width_voxels_))
      throw InputError(name_ + ": ramp width " + std::to_string(options_.ramp_width_m) + " m is " +
                       "not finite in voxels of " + std::to_string(resolution) + " m");
    if (const std::string problem = grid_problem(d, resolution, origin); !problem.empty())
      fail(20, "header: " + problem);
    // Lines are built from their runs (EncodedLine::encode of runs), never
    // expanded voxel by voxel: the cost follows the file's runs, not the
    // voxels it declares (a constant run of 32767 voxels is 6 bytes).
    Volume volume(d, resolution, origin, Element::unseen());
    std::vector<EncodedLine::Run> runs;
    std::size_t p = kHeaderBytes;
    std::uint64_t codes_bytes = 0;
    std::uint64_t element_bytes = 0;
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y) {
        const auto where = [&] { return "line y=" + std::to_string(y) + " z=" + std::to_string(z) + ": "; };
        std::int64_t x = 0;
        runs.clear();
        while (true) {
          if (size_ - p < 2) fail(p, where() + "truncated: no run code (the file ends)");
          const std::uint16_t code = get_u16(data_ + p);
          const std::size_t code_at = p;
          p += 2;
          codes_bytes += 2;
          if (code == kEndOfLine) break;
          const std::uint32_t length = code & ~kVaryingBit;
          const bool varying = (code & kVaryingBit) != 0;
          if (x + length > d.x)
            fail(code_at, where() + "run of " + std::to_string(length) + " voxels at x=" + std::to_string(x) +
                              " passes xdim " + std::to_string(d.x));
          const std::uint64_t need = varying ? 4ull * length : 4;
          if (size_ - p < need)
            fail(p, where() + "truncated: the run at byte " + std::to_string(code_at) + " needs " +
                        std::to_string(need) + " bytes of elements, the file has " + std::to_string(size_ - p));
          if (varying) {
            for (std::uint32_t k = 0; k < length; ++k) runs.push_back({element_at(p + 4 * k), 1});
          } else if (length > 0) {  // a constant run of no voxels holds an element and adds nothing
            runs.push_back({element_at(p), length});
          }
          p += need;
          element_bytes += need;
          x += length;
        }
        if (x != d.x)
          fail(p - 2,
               where() + "run lengths add up to " + std::to_string(x) + ", expected xdim " + std::to_string(d.x));
        EncodedLine line = EncodedLine::encode(runs);
        volume.exchange_line(y, z, line);
      }
    if (p != size_) fail(p, std::to_string(size_ - p) + " bytes after the last scanline");
    if (codes_bytes != static_cast<std::uint64_t>(run_bytes))
      fail(36, "header: run-code bytes " + std::to_string(run_bytes) + ", the scanlines hold " +
                   std::to_string(codes_bytes));
    if (element_bytes > static_cast<std::uint64_t>(element_bytes_max))
      fail(40, "header: element bytes " + std::to_string(element_bytes_max) + ", the scanlines hold " +
                   std::to_string(element_bytes) + " (more than the header allows)");
    return volume;
  }

 private:
  [[noreturn]] void fail(std::size_t offset, const std::string& what) const {
    throw InputError(name_ + ": byte " + std::to_string(offset) + ": " + what);
  }

  Element element_at(std::size_t p) const {
    const std::uint16_t value = get_u16(data_ + p);
    const std::uint16_t weight = get_u16(data_ + p + 2);
    const std::uint16_t confidence = weight & ~kFalseDataBit;
    if (confidence == 0 && !(weight & kFalseDataBit))
      return value < kVriSurfaceValue ? Element::empty() : Element::unseen();
    // VRIP's ramp: value 0 at +width/2 (in front), 65535 at -width/2, linear
    // between; distances here are positive in front, in voxels.
    const double distance = (0.5 - value / 65535.0) * ramp_width_voxels_;
    const double w = (weight & kFalseDataBit) ? 0.0 : confidence / 255.0;
    return Element::seen(static_cast<float>(distance), static_cast<float>(w), Vec3f{});
  }

  const std::uint8_t* data_;
  std::size_t size_;
  std::string name_;
  VriOptions options_;
  double ramp_width_voxels_ = kDefaultRampWidthVoxels;
};

}  // namespace

Volume parse_vri(std::span<const char> bytes, std::string_view name, const VriOptions& options) {
  return VriParser(bytes, name, options).parse();
}

Volume read_vri(const std::filesystem::path& path, const VriOptions& options) {
  const std::vector<char> bytes = read_file_bytes(path);
  return parse_vri(bytes, path.string(), options);
}

bool is_vri_path(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".vri";
}

}  // namespace holefill::volume
