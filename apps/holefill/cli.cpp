#include "cli.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace holefill::cli {

namespace {
std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}

bool parse_int(std::string_view s, int& value) {
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  return ec == std::errc{} && ptr == s.data() + s.size();
}
}  // namespace

bool register_command(Command command) {
  registry().push_back(std::move(command));
  return true;
}

const std::vector<Command>& commands() { return registry(); }

ProgressFn terminal_progress() {
  if (!::isatty(STDERR_FILENO)) return {};
  // Redraw at most ten times a second: the library may report very often.
  struct State {
    std::string stage;
    int percent = -1;
    std::chrono::steady_clock::time_point last{};
  };
  auto state = std::make_shared<State>();
  return [state](std::string_view stage, double fraction) {
    const int percent = static_cast<int>(std::lround(std::clamp(fraction, 0.0, 1.0) * 100));
    const auto now = std::chrono::steady_clock::now();
    const bool new_stage = stage != state->stage;
    if (!new_stage && (percent == state->percent ||
                       (percent < 100 && now - state->last < std::chrono::milliseconds(100))))
      return;
    if (new_stage && !state->stage.empty() && state->percent < 100) std::fputc('\n', stderr);
    state->stage = stage;
    state->percent = percent;
    state->last = now;
    std::fprintf(stderr, "\r%-12.*s %3d%%", static_cast<int>(stage.size()), stage.data(), percent);
    if (percent >= 100) std::fputc('\n', stderr);
    std::fflush(stderr);
  };
}

Box parse_box(const std::string& text, const std::string& option) {
  auto fail = [&] {
    throw InputError(option + ": '" + text + "' is not a box x0:x1,y0:y1,z0:z1 with x0 <= x1 etc.");
  };
  int v[6];
  std::size_t pos = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const std::size_t comma = axis < 2 ? text.find(',', pos) : text.size();
    if (comma == std::string::npos) fail();
    const std::string_view part(text.data() + pos, comma - pos);
    const std::size_t colon = part.find(':');
    if (colon == std::string_view::npos) fail();
    if (!parse_int(part.substr(0, colon), v[2 * axis]) || !parse_int(part.substr(colon + 1), v[2 * axis + 1]))
      fail();
    if (v[2 * axis] > v[2 * axis + 1]) fail();
    pos = comma + 1;
  }
  return {v[0], v[1], v[2], v[3], v[4], v[5]};
}

std::vector<float> parse_numbers(const std::string& text, std::size_t count, const std::string& option,
                                 std::string_view format) {
  std::vector<float> v(count);
  std::size_t pos = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t comma = i + 1 < count ? text.find(',', pos) : text.size();
    const std::string part = comma == std::string::npos || pos > text.size() ? std::string()
                                                                             : text.substr(pos, comma - pos);
    const auto [ptr, ec] = std::from_chars(part.data(), part.data() + part.size(), v[i]);
    if (part.empty() || ec != std::errc{} || ptr != part.data() + part.size() || !std::isfinite(v[i]))
      throw InputError(option + ": '" + text + "' is not " + std::string(format));
    pos = comma + 1;
  }
  return v;
}

Cone parse_cone(const std::string& text, const std::string& option) {
  const std::vector<float> v = parse_numbers(text, 4, option, "x,y,z,degrees");
  const Cone cone{.direction = {v[0], v[1], v[2]}, .half_angle_deg = v[3]};
  if (!(norm(cone.direction) > 0)) throw InputError(option + ": '" + text + "': the direction is zero");
  if (!(cone.half_angle_deg > 0 && cone.half_angle_deg <= 180))
    throw InputError(option + ": '" + text + "': the half angle is not in (0, 180] degrees");
  return cone;
}

std::array<Vec3f, 2> parse_bounds(const std::string& text, const std::string& option) {
  const std::vector<float> v = parse_numbers(text, 6, option, "six numbers x0,y0,z0,x1,y1,z1 (metres)");
  if (!(v[0] < v[3] && v[1] < v[4] && v[2] < v[5]))
    throw InputError(option + ": '" + text + "': the min corner must be below the max corner on every axis");
  return {Vec3f{v[0], v[1], v[2]}, Vec3f{v[3], v[4], v[5]}};
}

double parse_length_m(const std::string& text, const std::string& option) {
  double scale = 1.0;
  std::string number = text;
  for (const auto& [suffix, factor] : {std::pair{"mm", 1e-3}, {"cm", 1e-2}, {"m", 1.0}}) {
    const std::string s = suffix;
    if (number.size() > s.size() && number.compare(number.size() - s.size(), s.size(), s) == 0) {
      number.resize(number.size() - s.size());
      scale = factor;
      break;
    }
  }
  double value = 0;
  const auto [ptr, ec] = std::from_chars(number.data(), number.data() + number.size(), value);
  if (ec != std::errc{} || ptr != number.data() + number.size() || !std::isfinite(value) || value <= 0)
    throw InputError(option + ": '" + text + "' is not a positive length (e.g. 0.0005 or 0.5mm)");
  return value * scale;
}

std::pair<int, int> parse_image_size(const std::string& text, const std::string& option) {
  int w = 0, h = 0;
  if (!parse_pair(text, 'x', w, h) || w < 16 || w > 8192 || h < 16 || h > 8192)
    throw InputError(option + ": '" + text + "' is not WxH with each side in [16, 8192] pixels");
  return {w, h};
}

void check_output_path(const std::filesystem::path& path, std::string_view option,
                       std::initializer_list<std::string_view> extensions, bool may_create_folders) {
  namespace fs = std::filesystem;
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end())
    throw InputError(fmt::format("{}: '{}': the extension must be {}", option, path.string(),
                                 fmt::join(extensions, " or ")));
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw IoError(fmt::format("{}: '{}' is a folder", option, path.string()));
  // A FIFO, device or socket is never replaced, and a link is followed to
  // the file it names: refused here, before the work, not after it.
  try {
    output_target(path);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", option, e.what()));
  }
  fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  fs::file_status st = fs::status(dir, ec);
  // ENOENT and ENOTDIR both read as not_found; walk up to what exists.
  while (may_create_folders && st.type() == fs::file_type::not_found) {
    const fs::path up = dir.parent_path().empty() ? fs::path(".") : dir.parent_path();
    if (up == dir) break;
    dir = up;
    st = fs::status(dir, ec);
  }
  if (!fs::is_directory(st))
    throw IoError(fmt::format("{}: '{}': folder '{}' does not exist or is not a folder", option, path.string(),
                              dir.string()));
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw IoError(fmt::format("{}: '{}': folder '{}' is not writable: {}", option, path.string(), dir.string(),
                              std::strerror(errno)));
}

}  // namespace holefill::cli
