#pragma once
// Internal to holefill::io: the line and number scanning shared by the text
// mesh readers (OBJ, OFF, ascii STL). Never included from outside src/io.
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string_view>
#include <system_error>

namespace holefill::io::detail {

constexpr bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Walks a text one line at a time (LF or CRLF), counting lines from 1.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}
  // The next line without its line end; false at the end of the text.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t nl = text_.find('\n', pos_);
    const std::size_t stop = nl == std::string_view::npos ? text_.size() : nl;
    line = text_.substr(pos_, stop - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = nl == std::string_view::npos ? text_.size() : nl + 1;
    ++line_;
    return true;
  }
  std::size_t line_number() const { return line_; }
  std::size_t bytes_left() const { return text_.size() - pos_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_ = 0;
};

// Tokens of one line separated by blanks, with `comment` (if not 0) and
// everything after it dropped.
class Tokens {
 public:
  Tokens(std::string_view line, char comment) : line_(line) {
    if (comment != 0) {
      const std::size_t at = line_.find(comment);
      if (at != std::string_view::npos) line_ = line_.substr(0, at);
    }
  }
  // The next token, or empty at the end of the line.
  std::string_view next() {
    while (pos_ < line_.size() && is_blank(line_[pos_])) ++pos_;
    const std::size_t start = pos_;
    while (pos_ < line_.size() && !is_blank(line_[pos_])) ++pos_;
    return line_.substr(start, pos_ - start);
  }
  bool at_end() {
    while (pos_ < line_.size() && is_blank(line_[pos_])) ++pos_;
    return pos_ == line_.size();
  }

 private:
  std::string_view line_;
  std::size_t pos_ = 0;
};

enum class NumberStatus { kOk, kNotANumber, kOutOfRange, kNotFinite };

// A float from text, correctly rounded (no double rounding); an underflow to
// a subnormal or zero is fine, an overflow is out of range, "nan" and "inf"
// are not finite. A leading '+' is accepted (some writers emit it).
inline NumberStatus parse_float(std::string_view token, float& out) {
  const char* first = token.data();
  const char* last = token.data() + token.size();
  if (first != last && *first == '+' && token.size() > 1 && first[1] != '-' && first[1] != '+') ++first;
  if (first == last) return NumberStatus::kNotANumber;
  float f = 0;
  const auto [ptr, ec] = std::from_chars(first, last, f);
  if (ec == std::errc::result_out_of_range && ptr == last) {
    double d = 0;
    const auto [ptr64, ec64] = std::from_chars(first, last, d);
    if (ec64 != std::errc{} || !(std::abs(d) <= FLT_MIN)) return NumberStatus::kOutOfRange;
    out = static_cast<float>(d);
    return NumberStatus::kOk;
  }
  if (ec != std::errc{} || ptr != last) return NumberStatus::kNotANumber;
  if (!std::isfinite(f)) return NumberStatus::kNotFinite;
  out = f;
  return NumberStatus::kOk;
}

// A whole decimal integer (optional sign), or nullopt.
inline std::optional<std::int64_t> parse_integer(std::string_view token) {
  const char* first = token.data();
  const char* last = token.data() + token.size();
  if (first != last && *first == '+' && token.size() > 1 && first[1] != '-') ++first;
  std::int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (first == last || ec != std::errc{} || ptr != last) return std::nullopt;
  return v;
}

}  // namespace holefill::io::detail
