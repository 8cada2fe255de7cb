// .conf files: `bmesh FILE tx ty tz qx qy qz qw` lines, one per scan.
#include <charconv>
#include <cmath>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "scan/scan.h"

namespace holefill::scan {

namespace {

constexpr std::string_view kFieldNames[7] = {"tx", "ty", "tz", "qx", "qy", "qz", "qw"};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

// Messages quote user text; keep them one printable line of bounded length.
std::string quote_word(std::string_view word) {
  std::string out;
  for (char c : word.substr(0, 40)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (word.size() > 40) out += "...";
  return "'" + out + "'";
}

}  // namespace

std::vector<ConfEntry> parse_conf(std::string_view text, std::string_view name, const std::filesystem::path& folder) {
  std::vector<ConfEntry> entries;
  int line_number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    const auto where = [&] { return fmt::format("{}:{}: ", name, line_number); };

    const std::vector<std::string_view> words = split_words(line);
    if (words.empty() || words[0].front() == '#') continue;
    // `camera` gives a viewpoint and `mesh` a reference mesh (the dragon's
    // cylindrical scan); neither is a range grid to merge.
    if (words[0] == "camera" || words[0] == "mesh") continue;
    if (words[0] != "bmesh")
      throw InputError(where() + "unknown keyword " + quote_word(words[0]) + " (expected bmesh, camera or mesh)");
    if (words.size() != 9)
      throw InputError(
          where() + fmt::format("bmesh needs a file and 7 numbers, found {}", words.size() < 2 ? 0 : words.size() - 2));
    float v[7];
    for (int i = 0; i < 7; ++i) {
      std::string_view word = words[2 + i];
      double value = 0;
      // from_chars takes no '+' sign, strtod (which wrote these files' cousins) does.
      if (word.size() > 1 && word[0] == '+' && word[1] != '-') word.remove_prefix(1);
      const auto [ptr, ec] = std::from_chars(word.data(), word.data() + word.size(), value);
      if (ec == std::errc::result_out_of_range ||
          (ec == std::errc{} && ptr == word.data() + word.size() && !std::isfinite(static_cast<float>(value))))
        throw InputError(where() + fmt::format("bmesh field {}: {} is not finite", kFieldNames[i], quote_word(word)));
      if (ec != std::errc{} || ptr != word.data() + word.size())
        throw InputError(where() + fmt::format("bmesh field {}: {} is not a number", kFieldNames[i], quote_word(word)));
      v[i] = static_cast<float>(value);
    }
    const double qn = std::sqrt(double{v[3]} * v[3] + double{v[4]} * v[4] + double{v[5]} * v[5] + double{v[6]} * v[6]);
    if (!(qn > 1e-12)) throw InputError(where() + "bmesh quaternion is zero");
    ConfEntry entry;
    entry.file = folder / std::filesystem::path(std::string(words[1]));
    entry.to_world.t = {v[0], v[1], v[2]};
    entry.to_world.q = {static_cast<float>(v[3] / qn), static_cast<float>(v[4] / qn), static_cast<float>(v[5] / qn),
                        static_cast<float>(v[6] / qn)};
    entry.line = line_number;
    entries.push_back(std::move(entry));
  }
  return entries;
}

std::vector<ConfEntry> read_conf(const std::filesystem::path& path) {
  const std::vector<char> bytes = read_file_bytes(path);
  return parse_conf(std::string_view(bytes.data(), bytes.size()), path.filename().string(), path.parent_path());
}

void write_conf(std::span<const ConfEntry> entries, const std::filesystem::path& path) {
  for (const ConfEntry& entry : entries) {
    const std::string file = entry.file.generic_string();
    if (file.empty() || file.find_first_of(" \t\r\n") != std::string::npos)
      throw InputError(
          fmt::format("{}: scan file name {} is empty or has white space", path.string(), quote_word(file)));
  }
  write_file_atomically(path, [&](std::ostream& out) {
    for (const ConfEntry& entry : entries) {
      const RigidTransform& x = entry.to_world;
      out << fmt::format("bmesh {} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g}\n", entry.file.generic_string(),
                         x.t.x, x.t.y, x.t.z, x.q[0], x.q[1], x.q[2], x.q[3]);
    }
  });
}

std::vector<ConfEntry> files_relative_to(std::span<const ConfEntry> entries, const std::filesystem::path& conf_path) {
  namespace fs = std::filesystem;
  const fs::path folder = fs::weakly_canonical(fs::absolute(conf_path).parent_path());
  std::vector<ConfEntry> out(entries.begin(), entries.end());
  for (ConfEntry& e : out) {
    const fs::path file = fs::weakly_canonical(fs::absolute(e.file));
    const fs::path relative = file.lexically_relative(folder);
    e.file = relative.empty() ? file : relative;
  }
  return out;
}

}  // namespace holefill::scan
