#include <array>
#include <utility>

#include "io/detail/ply_types.h"

namespace holefill::io::detail {

std::string_view type_name(PlyType type) {
  switch (type) {
    case PlyType::kInt8: return "char";
    case PlyType::kUInt8: return "uchar";
    case PlyType::kInt16: return "short";
    case PlyType::kUInt16: return "ushort";
    case PlyType::kInt32: return "int";
    case PlyType::kUInt32: return "uint";
    case PlyType::kFloat32: return "float";
    case PlyType::kFloat64: return "double";
  }
  return "?";
}

std::optional<PlyType> parse_type_name(std::string_view name) {
  static constexpr std::array<std::pair<std::string_view, PlyType>, 16> kNames{{
      {"char", PlyType::kInt8},
      {"int8", PlyType::kInt8},
      {"uchar", PlyType::kUInt8},
      {"uint8", PlyType::kUInt8},
      {"short", PlyType::kInt16},
      {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUInt16},
      {"uint16", PlyType::kUInt16},
      {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},
      {"uint", PlyType::kUInt32},
      {"uint32", PlyType::kUInt32},
      {"float", PlyType::kFloat32},
      {"float32", PlyType::kFloat32},
      {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64},
  }};
  for (const auto& [text, type] : kNames) {
    if (text == name) return type;
  }
  return std::nullopt;
}

}  // namespace holefill::io::detail

namespace holefill::io {

PlyValues PlyValues::of_type(PlyType type) {
  PlyValues v;
  switch (type) {
    case PlyType::kInt8: v.data_ = std::vector<std::int8_t>(); break;
    case PlyType::kUInt8: v.data_ = std::vector<std::uint8_t>(); break;
    case PlyType::kInt16: v.data_ = std::vector<std::int16_t>(); break;
    case PlyType::kUInt16: v.data_ = std::vector<std::uint16_t>(); break;
    case PlyType::kInt32: v.data_ = std::vector<std::int32_t>(); break;
    case PlyType::kUInt32: v.data_ = std::vector<std::uint32_t>(); break;
    case PlyType::kFloat32: v.data_ = std::vector<float>(); break;
    case PlyType::kFloat64: break;
  }
  return v;
}

}  // namespace holefill::io

namespace holefill::io::detail {

std::string quote_token(std::string_view text) {
  constexpr std::size_t kMaxChars = 32;
  std::string out;
  for (std::size_t i = 0; i < text.size() && i < kMaxChars; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (text.size() > kMaxChars) out += "...";
  return out;
}

}  // namespace holefill::io::detail
