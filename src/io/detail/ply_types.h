#pragma once
// Internal to holefill::io: facts about the PLY scalar types shared by the
// reader and the writers. Never included from outside src/io.
#include <charconv>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>

#include "io/io.h"

namespace holefill::io::detail {

// Size in bytes of one value of `type` in a binary PLY file.
constexpr std::size_t type_size(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUInt8: return 1;
    case PlyType::kInt16:
    case PlyType::kUInt16: return 2;
    case PlyType::kInt32:
    case PlyType::kUInt32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

constexpr bool is_integer(PlyType type) { return type != PlyType::kFloat32 && type != PlyType::kFloat64; }

// Smallest and largest value of an integer type.
constexpr double type_min(PlyType type) {
  switch (type) {
    case PlyType::kInt8: return -128.0;
    case PlyType::kInt16: return -32768.0;
    case PlyType::kInt32: return -2147483648.0;
    default: return 0.0;
  }
}
constexpr double type_max(PlyType type) {
  switch (type) {
    case PlyType::kInt8: return 127.0;
    case PlyType::kUInt8: return 255.0;
    case PlyType::kInt16: return 32767.0;
    case PlyType::kUInt16: return 65535.0;
    case PlyType::kInt32: return 2147483647.0;
    case PlyType::kUInt32: return 4294967295.0;
    default: return 0.0;
  }
}

// Whether a finite double rounds to a finite float: below FLT_MAX plus half
// a float ulp at the top of the range (2^103), which rounds down to FLT_MAX.
inline bool rounds_to_finite_float(double v) {
  constexpr double kLimit = 340282356779733661637539395458142568448.0;  // FLT_MAX + 2^103
  return v < kLimit && v > -kLimit;
}

// The classic header name of a type ("uchar", "float"), as written.
std::string_view type_name(PlyType type);

// Parses a header type name, classic ("uchar") or sized ("uint8").
std::optional<PlyType> parse_type_name(std::string_view name);

// `text` made safe to quote in a one-line message: at most 32 characters,
// non-printable bytes as '?'.
std::string quote_token(std::string_view text);

// Throws InputError naming `path` unless every triangle index is below the
// vertex count and every coordinate is finite: a writer never produces a file
// that read_mesh would refuse.
void check_mesh_for_writing(const Mesh& mesh, const std::filesystem::path& path);

// Output staged in memory and handed to the stream in large blocks: one
// virtual stream call per megabyte instead of one per value.
class OutBuffer {
 public:
  explicit OutBuffer(std::ostream& out) : out_(out) { buffer_.reserve(kBlockBytes + 64); }
  OutBuffer(const OutBuffer&) = delete;
  OutBuffer& operator=(const OutBuffer&) = delete;
  ~OutBuffer() = default;

  void append(std::string_view text) {
    buffer_.append(text);
    if (buffer_.size() >= kBlockBytes) flush();
  }
  void append(char c) {
    buffer_.push_back(c);
    if (buffer_.size() >= kBlockBytes) flush();
  }
  // The raw bytes of `value`, reversed when `swap`.
  template <typename T>
  void append_binary(T value, bool swap) {
    char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    if (swap) {
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
    }
    append(std::string_view(bytes, sizeof(T)));
  }
  // Shortest text that reads back to exactly `value` (std::to_chars).
  template <typename T>
  void append_number(T value) {
    char text[64];
    const auto result = std::to_chars(text, text + sizeof(text), value);
    append(std::string_view(text, result.ptr - text));
  }
  // "a b c": append_number of each, one space apart (a position, a triangle).
  template <typename T>
  void append_numbers(T a, T b, T c) {
    append_number(a);
    append(' ');
    append_number(b);
    append(' ');
    append_number(c);
  }
  void flush() {
    out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
    buffer_.clear();
  }

 private:
  static constexpr std::size_t kBlockBytes = std::size_t{1} << 20;
  std::ostream& out_;
  std::string buffer_;
};

}  // namespace holefill::io::detail
