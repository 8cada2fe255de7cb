// The generic PLY reader. Hostile input is the normal case here (the parser
// is fuzzed): every read is bounds-checked, and every allocation is sized by
// a header count only after that count was checked against the bytes that
// actually follow the header.
#include <algorithm>
#include <bit>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <system_error>
#include <utility>

#include "io/detail/ply_types.h"
#include "io/io.h"

namespace holefill::io {

const PlyProperty* PlyElement::find(std::string_view property_name) const {
  for (const auto& p : properties) {
    if (p.name == property_name) return &p;
  }
  return nullptr;
}

PlyProperty* PlyElement::find(std::string_view property_name) {
  return const_cast<PlyProperty*>(std::as_const(*this).find(property_name));
}

const PlyElement* PlyData::find(std::string_view element_name) const {
  for (const auto& e : elements) {
    if (e.name == element_name) return &e;
  }
  return nullptr;
}

PlyElement* PlyData::find(std::string_view element_name) {
  return const_cast<PlyElement*>(std::as_const(*this).find(element_name));
}

namespace {

constexpr bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }
constexpr bool is_line_space(char c) { return is_space(c) && c != '\n'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// Splits on blanks; a header line has at most a handful of tokens, and a
// garbage line with thousands is rejected by its keyword anyway.
std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
  return tokens;
}

// The text after a keyword and the one blank that follows it.
std::string_view rest_after_keyword(std::string_view line, std::size_t keyword_size) {
  std::string_view rest = line.substr(keyword_size);
  if (!rest.empty() && is_line_space(rest.front())) rest.remove_prefix(1);
  return rest;
}

template <typename T>
T load_raw(const char* p, bool swap) {
  T value;
  if (!swap) {
    std::memcpy(&value, p, sizeof(T));
    return value;
  }
  char reversed[sizeof(T)];
  for (std::size_t i = 0; i < sizeof(T); ++i) reversed[i] = p[sizeof(T) - 1 - i];
  std::memcpy(&value, reversed, sizeof(T));
  return value;
}

// One value of `type` at p (which has type_size(type) readable bytes).
double load_value(PlyType type, const char* p, bool swap) {
  switch (type) {
    case PlyType::kInt8: return load_raw<std::int8_t>(p, swap);
    case PlyType::kUInt8: return load_raw<std::uint8_t>(p, swap);
    case PlyType::kInt16: return load_raw<std::int16_t>(p, swap);
    case PlyType::kUInt16: return load_raw<std::uint16_t>(p, swap);
    case PlyType::kInt32: return load_raw<std::int32_t>(p, swap);
    case PlyType::kUInt32: return load_raw<std::uint32_t>(p, swap);
    case PlyType::kFloat32: return load_raw<float>(p, swap);
    case PlyType::kFloat64: return load_raw<double>(p, swap);
  }
  return 0;
}

// A strided column of one scalar property of a list-free element, into
// values held at the property's own type: the hot path for vertices, one
// tight loop per type instead of a switch per value.
template <typename T>
void load_column(const char* first, std::size_t stride, std::size_t count, bool swap, PlyValues& values) {
  std::vector<T>& out = *values.as_vector<T>();
  out.resize(count);
  for (std::size_t i = 0; i < count; ++i) out[i] = load_raw<T>(first + i * stride, swap);
}

void load_column(PlyType type, const char* first, std::size_t stride, std::size_t count, bool swap, PlyValues& values) {
  values = PlyValues::of_type(type);
  switch (type) {
    case PlyType::kInt8: return load_column<std::int8_t>(first, stride, count, swap, values);
    case PlyType::kUInt8: return load_column<std::uint8_t>(first, stride, count, swap, values);
    case PlyType::kInt16: return load_column<std::int16_t>(first, stride, count, swap, values);
    case PlyType::kUInt16: return load_column<std::uint16_t>(first, stride, count, swap, values);
    case PlyType::kInt32: return load_column<std::int32_t>(first, stride, count, swap, values);
    case PlyType::kUInt32: return load_column<std::uint32_t>(first, stride, count, swap, values);
    case PlyType::kFloat32: return load_column<float>(first, stride, count, swap, values);
    case PlyType::kFloat64: return load_column<double>(first, stride, count, swap, values);
  }
}

class PlyParser {
 public:
  PlyParser(std::span<const char> bytes, std::string_view name)
      : begin_(bytes.data()), end_(bytes.data() + bytes.size()), name_(name) {}

  PlyData parse() {
    parse_header();
    check_counts_against_size();
    if (data_.format == PlyFormat::kAscii) {
      parse_ascii();
    } else {
      parse_binary(data_.format == PlyFormat::kBinaryBigEndian ? !kHostIsBigEndian : kHostIsBigEndian);
    }
    return std::move(data_);
  }

 private:
  static constexpr bool kHostIsBigEndian = std::endian::native == std::endian::big;

  [[noreturn]] void fail(const std::string& what) const { throw InputError(name_ + ": " + what); }
  [[noreturn]] void fail_header(std::size_t line, const std::string& what) const {
    fail("header line " + std::to_string(line) + ": " + what);
  }
  std::string item_place(const PlyElement& e, std::size_t item) const {
    return "element " + e.name + " " + std::to_string(item);
  }
  std::string item_place(const PlyElement& e, std::size_t item, const PlyProperty& p) const {
    return item_place(e, item) + ", property " + p.name;
  }

  // The next header line without its line end, or false at the end of input.
  bool next_line(std::string_view& line) {
    if (pos_ == end_) return false;
    const char* nl = static_cast<const char*>(std::memchr(pos_, '\n', end_ - pos_));
    const char* stop = nl ? nl : end_;
    line = std::string_view(pos_, stop - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = nl ? nl + 1 : end_;
    ++line_;
    return true;
  }

  void parse_header() {
    pos_ = begin_;
    std::string_view line;
    if (!next_line(line)) fail("empty file");
    if (trim(line) != "ply") fail("not a PLY file (first line is not 'ply')");
    bool has_format = false;
    while (true) {
      if (!next_line(line)) fail_header(line_, "header has no end_header line (truncated file?)");
      const auto tokens = split(line);
      if (tokens.empty()) continue;  // blank lines change nothing
      const std::string_view keyword = tokens[0];
      if (keyword == "comment") {
        data_.comments.emplace_back(rest_after_keyword(line, keyword.size()));
      } else if (keyword == "obj_info") {
        data_.obj_info.emplace_back(rest_after_keyword(line, keyword.size()));
      } else if (keyword == "format") {
        parse_format(tokens, has_format);
        has_format = true;
      } else if (keyword == "element") {
        if (!has_format) fail_header(line_, "element before the format line");
        parse_element(tokens);
      } else if (keyword == "property") {
        parse_property(tokens);
      } else if (keyword == "end_header") {
        if (tokens.size() != 1) fail_header(line_, "unexpected text after end_header");
        break;
      } else if (tokens.size() == 1 && data_.elements.empty()) {
        // The documented tolerance: a lone unknown word before the first
        // element (Stanford's stray "bye") cannot be a misspelt element or
        // property declaration, so skipping it cannot change the layout.
      } else {
        fail_header(line_, "unknown keyword '" + detail::quote_token(keyword) + "'");
      }
    }
    if (!has_format) fail_header(line_, "no format line before end_header");
    for (std::size_t i = 0; i < data_.elements.size(); ++i) {
      const PlyElement& e = data_.elements[i];
      if (e.count > 0 && e.properties.empty()) {
        fail_header(element_lines_[i],
                    "element " + e.name + " has " + std::to_string(e.count) + " items but no properties");
      }
    }
    body_ = pos_;
    body_line_ = line_ + 1;
  }

  void parse_format(const std::vector<std::string_view>& tokens, bool has_format) {
    if (has_format) fail_header(line_, "second format line");
    if (!data_.elements.empty()) fail_header(line_, "format line after an element");
    if (tokens.size() != 3) fail_header(line_, "format line needs a format and a version");
    if (tokens[1] == "ascii") {
      data_.format = PlyFormat::kAscii;
    } else if (tokens[1] == "binary_little_endian") {
      data_.format = PlyFormat::kBinaryLittleEndian;
    } else if (tokens[1] == "binary_big_endian") {
      data_.format = PlyFormat::kBinaryBigEndian;
    } else {
      fail_header(line_, "unknown format '" + detail::quote_token(tokens[1]) + "'");
    }
    double version = 0;
    const auto [ptr, ec] = std::from_chars(tokens[2].data(), tokens[2].data() + tokens[2].size(), version);
    if (ec != std::errc{} || ptr != tokens[2].data() + tokens[2].size() || version != 1.0) {
      fail_header(line_, "unsupported version '" + detail::quote_token(tokens[2]) + "' (only 1.0)");
    }
  }

  void parse_element(const std::vector<std::string_view>& tokens) {
    if (tokens.size() != 3) fail_header(line_, "element line needs a name and a count");
    if (data_.find(tokens[1])) {
      fail_header(line_, "second element called '" + detail::quote_token(tokens[1]) + "'");
    }
    std::uint64_t count = 0;
    const auto [ptr, ec] = std::from_chars(tokens[2].data(), tokens[2].data() + tokens[2].size(), count);
    if (ec != std::errc{} || ptr != tokens[2].data() + tokens[2].size() ||
        count > std::numeric_limits<std::size_t>::max()) {
      fail_header(line_,
                  "element " + detail::quote_token(tokens[1]) + ": bad count '" + detail::quote_token(tokens[2]) + "'");
    }
    PlyElement& e = data_.elements.emplace_back();
    e.name = std::string(tokens[1]);
    e.count = static_cast<std::size_t>(count);
    element_lines_.push_back(line_);
  }

  PlyType header_type(std::string_view text) const {
    const auto type = detail::parse_type_name(text);
    if (!type) fail_header(line_, "unknown property type '" + detail::quote_token(text) + "'");
    return *type;
  }

  void parse_property(const std::vector<std::string_view>& tokens) {
    if (data_.elements.empty()) fail_header(line_, "property before any element");
    PlyElement& e = data_.elements.back();
    PlyProperty p;
    if (tokens.size() >= 2 && tokens[1] == "list") {
      if (tokens.size() != 5) fail_header(line_, "list property needs a count type, a value type and a name");
      p.is_list = true;
      p.count_type = header_type(tokens[2]);
      if (!detail::is_integer(p.count_type)) {
        fail_header(line_, "list count type '" + std::string(tokens[2]) + "' is not an integer type");
      }
      p.type = header_type(tokens[3]);
      p.name = std::string(tokens[4]);
    } else {
      if (tokens.size() != 3) fail_header(line_, "property line needs a type and a name");
      p.type = header_type(tokens[1]);
      p.name = std::string(tokens[2]);
    }
    if (e.find(p.name)) {
      fail_header(line_, "element " + e.name + ": second property called '" + detail::quote_token(p.name) + "'");
    }
    e.properties.push_back(std::move(p));
  }

  // Every item needs some bytes even when its lists are empty: a binary item
  // its scalars and list counts, an ascii item one digit and one blank per
  // value. Rejecting counts that cannot fit is what keeps a lying header from
  // making the reader allocate gigabytes for a tiny file.
  void check_counts_against_size() {
    const bool is_ascii = data_.format == PlyFormat::kAscii;
    const std::uint64_t available = static_cast<std::uint64_t>(end_ - body_) + (is_ascii ? 1 : 0);
    std::uint64_t needed = 0;
    for (std::size_t i = 0; i < data_.elements.size(); ++i) {
      const PlyElement& e = data_.elements[i];
      std::uint64_t item_bytes = 0;
      for (const auto& p : e.properties) {
        item_bytes += is_ascii ? 2 : detail::type_size(p.is_list ? p.count_type : p.type);
      }
      if (e.count == 0) continue;
      if (e.count > (available - needed) / item_bytes) {
        fail_header(element_lines_[i], "element " + e.name + ": count " + std::to_string(e.count) +
                                           " cannot fit in the " + std::to_string(end_ - body_) +
                                           " bytes after the header");
      }
      needed += e.count * item_bytes;
    }
  }

  void parse_binary(bool swap) {
    const char* p = body_;
    for (PlyElement& e : data_.elements) {
      const bool has_list =
          std::any_of(e.properties.begin(), e.properties.end(), [](const PlyProperty& q) { return q.is_list; });
      if (!has_list) {
        std::size_t stride = 0;
        for (const auto& q : e.properties) stride += detail::type_size(q.type);
        // Checked against the file size by check_counts_against_size.
        std::size_t offset = 0;
        for (PlyProperty& q : e.properties) {
          load_column(q.type, p + offset, stride, e.count, swap, q.values);
          offset += detail::type_size(q.type);
        }
        p += stride * e.count;
        continue;
      }
      const std::vector<std::uint64_t> list_values = count_list_values(e, p, swap);
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        PlyProperty& q = e.properties[k];
        q.values = PlyValues::of_type(q.type);
        if (q.is_list) {
          q.offsets.reserve(e.count + 1);
          q.offsets.push_back(0);
          q.values.reserve(list_values[k]);
        } else {
          q.values.reserve(e.count);
        }
      }
      for (std::size_t i = 0; i < e.count; ++i) {
        for (PlyProperty& q : e.properties) {
          if (!q.is_list) {
            const std::size_t size = detail::type_size(q.type);
            if (static_cast<std::size_t>(end_ - p) < size) fail_truncated(e, i, q, p);
            q.values.push_back(load_value(q.type, p, swap));
            p += size;
            continue;
          }
          const std::size_t count_size = detail::type_size(q.count_type);
          if (static_cast<std::size_t>(end_ - p) < count_size) fail_truncated(e, i, q, p);
          const double count = load_value(q.count_type, p, swap);
          if (count < 0) {
            fail(item_place(e, i, q) + ": negative list count " + std::to_string(static_cast<long long>(count)) +
                 " (binary, byte offset " + std::to_string(p - begin_) + ")");
          }
          p += count_size;
          const auto n = static_cast<std::size_t>(count);
          const std::size_t size = detail::type_size(q.type);
          if (n > static_cast<std::size_t>(end_ - p) / size) fail_truncated(e, i, q, p);
          for (std::size_t k = 0; k < n; ++k, p += size) q.values.push_back(load_value(q.type, p, swap));
          q.offsets.push_back(q.values.size());
        }
      }
    }
    if (p != end_) {
      fail(std::to_string(end_ - p) + " bytes after the last element (binary, byte offset " +
           std::to_string(p - begin_) + "): the header's counts are too small");
    }
  }

  // How many values each list property of `e` holds, from a first pass over
  // its items that reads only the list counts, so that each list is
  // reserved once, exactly, instead of growing by doubling (up to twice its
  // size). The pass stops early at anything wrong; the reading pass then
  // reports it at its place, and the counts so far are only an
  // underestimate.
  std::vector<std::uint64_t> count_list_values(const PlyElement& e, const char* p, bool swap) const {
    std::vector<std::uint64_t> totals(e.properties.size(), 0);
    for (std::size_t i = 0; i < e.count; ++i) {
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& q = e.properties[k];
        if (!q.is_list) {
          const std::size_t size = detail::type_size(q.type);
          if (static_cast<std::size_t>(end_ - p) < size) return totals;
          p += size;
          continue;
        }
        const std::size_t count_size = detail::type_size(q.count_type);
        if (static_cast<std::size_t>(end_ - p) < count_size) return totals;
        const double count = load_value(q.count_type, p, swap);
        p += count_size;
        const std::size_t size = detail::type_size(q.type);
        if (count < 0 || static_cast<std::size_t>(count) > static_cast<std::size_t>(end_ - p) / size) return totals;
        totals[k] += static_cast<std::size_t>(count);
        p += static_cast<std::size_t>(count) * size;
      }
    }
    return totals;
  }

  [[noreturn]] void fail_truncated(const PlyElement& e, std::size_t item, const PlyProperty& q, const char* p) const {
    fail(item_place(e, item, q) + ": truncated data (binary, byte offset " + std::to_string(p - begin_) + ")");
  }

  // Skips blanks and line ends before an item, counting lines.
  void skip_to_token(const char*& p) {
    while (p != end_ && is_space(*p)) {
      if (*p == '\n') ++ascii_line_;
      ++p;
    }
  }

  // The next token on the current line; empty at a line end or end of input.
  std::string_view token_on_line(const char*& p) const {
    while (p != end_ && is_line_space(*p)) ++p;
    const char* start = p;
    while (p != end_ && !is_space(*p)) ++p;
    return std::string_view(start, p - start);
  }

  std::string ascii_place(const PlyElement& e, std::size_t item, const PlyProperty& q) const {
    return item_place(e, item, q) + " (line " + std::to_string(ascii_line_) + ")";
  }

  double ascii_value(std::string_view token, PlyType type, const PlyElement& e, std::size_t item,
                     const PlyProperty& q) const {
    if (token.empty()) fail(ascii_place(e, item, q) + ": missing value (line ends early)");
    const char* first = token.data();
    const char* last = token.data() + token.size();
    // from_chars rejects a leading '+', which some writers emit.
    if (*first == '+' && token.size() > 1 && first[1] != '-' && first[1] != '+') ++first;
    if (detail::is_integer(type)) {
      std::int64_t v = 0;
      const auto [ptr, ec] = std::from_chars(first, last, v);
      if (ec != std::errc{} || ptr != last) {
        fail(ascii_place(e, item, q) + ": '" + detail::quote_token(token) + "' is not an integer");
      }
      if (static_cast<double>(v) < detail::type_min(type) || static_cast<double>(v) > detail::type_max(type)) {
        fail(ascii_place(e, item, q) + ": " + std::string(token) + " out of range for " +
             std::string(detail::type_name(type)));
      }
      return static_cast<double>(v);
    }
    const auto bad = [&](std::string_view why) {
      fail(ascii_place(e, item, q) + ": '" + detail::quote_token(token) + "' " + std::string(why));
    };
    if (type == PlyType::kFloat32) {
      // Parsed as float directly: correctly rounded, no double rounding.
      float f = 0;
      const auto [ptr, ec] = std::from_chars(first, last, f);
      if (ec == std::errc::result_out_of_range && ptr == last) {
        // from_chars also calls an underflow to a subnormal or zero out of
        // range; those are fine, an overflow is not.
        double d = 0;
        const auto [ptr64, ec64] = std::from_chars(first, last, d);
        if (ec64 != std::errc{} || !(std::abs(d) <= FLT_MIN)) bad("out of range for float");
        return static_cast<double>(static_cast<float>(d));
      }
      if (ec != std::errc{} || ptr != last) bad("is not a number");
      return static_cast<double>(f);
    }
    double v = 0;
    const auto [ptr, ec] = std::from_chars(first, last, v);
    if (ec == std::errc::result_out_of_range && ptr == last) bad("out of range for double");
    if (ec != std::errc{} || ptr != last) bad("is not a number");
    return v;
  }

  // Ascii bodies are read one item per line, as the format defines: an item
  // that ends early or a line with extra values is an error at that line
  // rather than a silent shift of every later value.
  void parse_ascii() {
    const char* p = body_;
    ascii_line_ = body_line_;
    for (PlyElement& e : data_.elements) {
      for (PlyProperty& q : e.properties) {
        q.values = PlyValues::of_type(q.type);
        if (q.is_list) {
          q.offsets.reserve(e.count + 1);
          q.offsets.push_back(0);
        } else {
          q.values.reserve(e.count);
        }
      }
      for (std::size_t i = 0; i < e.count; ++i) {
        skip_to_token(p);
        if (p == end_) {
          fail(item_place(e, i) + ": truncated data (ascii, line " + std::to_string(ascii_line_) + ")");
        }
        for (PlyProperty& q : e.properties) {
          if (!q.is_list) {
            q.values.push_back(ascii_value(token_on_line(p), q.type, e, i, q));
            continue;
          }
          const double count = ascii_value(token_on_line(p), q.count_type, e, i, q);
          if (count < 0) {
            fail(ascii_place(e, i, q) + ": negative list count " + std::to_string(static_cast<long long>(count)));
          }
          // Each value is read from the same line, so a huge count fails at
          // the line end; memory grows only with the bytes actually read.
          const auto n = static_cast<std::size_t>(count);
          for (std::size_t k = 0; k < n; ++k) q.values.push_back(ascii_value(token_on_line(p), q.type, e, i, q));
          q.offsets.push_back(q.values.size());
        }
        while (p != end_ && is_line_space(*p)) ++p;
        if (p != end_ && *p != '\n') {
          fail(item_place(e, i) + " (line " + std::to_string(ascii_line_) +
               "): more values on the line than the header declares");
        }
      }
    }
    skip_to_token(p);
    if (p != end_) {
      fail("line " + std::to_string(ascii_line_) + ": data after the last element: the header's counts are too small");
    }
  }

  const char* begin_;
  const char* end_;
  std::string name_;
  PlyData data_;
  const char* pos_ = nullptr;               // header cursor
  std::size_t line_ = 0;                    // current header line, 1-based
  const char* body_ = nullptr;              // first byte after end_header's line end
  std::size_t body_line_ = 0;               // line number of the first body line
  std::size_t ascii_line_ = 0;              // current body line (ascii)
  std::vector<std::size_t> element_lines_;  // header line of each element
};

}  // namespace

std::optional<std::string> PlyData::obj_info_value(std::string_view key) const {
  for (const auto& line : obj_info) {
    std::string_view text = trim(line);
    std::size_t end = 0;
    while (end < text.size() && !is_space(text[end])) ++end;
    if (text.substr(0, end) == key) return std::string(trim(text.substr(end)));
  }
  return std::nullopt;
}

PlyData parse_ply(std::span<const char> bytes, std::string_view name) { return PlyParser(bytes, name).parse(); }

PlyData read_ply(const std::filesystem::path& path) {
  const std::vector<char> bytes = read_file_bytes(path);
  return parse_ply(bytes, path.string());
}

}  // namespace holefill::io
