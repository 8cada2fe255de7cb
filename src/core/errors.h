#pragma once
// The exceptions holefill throws. Each message says where (file, line,
// element, field) and what is wrong, so the CLI can print it as one line.
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace holefill {

// Bad input data or arguments: a malformed file, an index out of range, a
// value out of its documented range. The CLI exits with status 2.
class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// The operating system refused: a file cannot be opened, read, written or
// renamed. The CLI exits with status 3.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A computation produced a non-finite or otherwise unusable number.
// The CLI exits with status 4.
class NumericError : public std::range_error {
 public:
  using std::range_error::range_error;
};

// The work would need more memory than the caller allows (an options
// struct's max_memory_bytes): refused before anything large is allocated,
// with the estimate in the message. The CLI exits with status 6.
class ResourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// `message` (a library error) with each option field of `names` (first)
// replaced by what the caller calls it (second: a flag, an argument), where
// the field stands as a word of its own: after the start, a space or '(',
// before ':', ')', ',', a space or the end. So "threads" in
// "/data/threads/a.ply" is left as it is.
std::string rename_fields(std::string message, std::span<const std::pair<std::string_view, std::string_view>> names);

}  // namespace holefill
