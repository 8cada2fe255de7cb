#include "cli.h"

#include "pipeline/pipeline.h"
#include "volume/volume.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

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

namespace {
// The memory limits added to the command being set up (MemoryLimit::add_to),
// so that its run function can check them before anything else.
std::vector<const MemoryLimit*>* g_setup_limits = nullptr;
}  // namespace

bool register_command(Command command) {
  // Every --max-memory is parsed before the command starts: a bad size is
  // refused even where the command would never have consulted it.
  command.setup = [setup = std::move(command.setup)](CLI::App& app) -> RunFn {
    auto limits = std::make_shared<std::vector<const MemoryLimit*>>();
    g_setup_limits = limits.get();
    RunFn run = setup(app);
    g_setup_limits = nullptr;
    if (limits->empty()) return run;
    return [run = std::move(run), limits] {
      for (const MemoryLimit* limit : *limits) (void)limit->bytes();
      return run();
    };
  };
  registry().push_back(std::move(command));
  return true;
}

const std::vector<Command>& commands() { return registry(); }

bool built_with(Feature feature) {
  switch (feature) {
    case Feature::kVdb: return HOLEFILL_WITH_VDB != 0;
    case Feature::kViewer: return HOLEFILL_WITH_VIEWER != 0;
  }
  return false;
}

int missing_feature(Feature feature, std::string_view what) {
  if (feature == Feature::kVdb)
    throw UsageError(
        fmt::format("{}: this build has no OpenVDB support (configure with -DHOLEFILL_WITH_VDB=ON)", what));
  throw UsageError(fmt::format("{}: this build has no viewer (configure with -DHOLEFILL_WITH_VIEWER=ON)", what));
}

void require(Feature feature, std::string_view what) {
  if (!built_with(feature)) missing_feature(feature, what);
}

namespace {
std::vector<std::string> g_command_line;
}  // namespace

void set_command_line(int argc, char** argv) { g_command_line.assign(argv, argv + argc); }

int run_tool(std::string_view tool) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw IoError(fmt::format("cannot find this program's folder to run {}: {}", tool, ec.message()));
  const fs::path path = self.parent_path() / tool;
  std::vector<std::string> args = g_command_line;
  if (args.empty()) args.emplace_back();
  args[0] = path.string();
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  std::fflush(stderr);
  ::execv(path.c_str(), argv.data());
  throw IoError(fmt::format("cannot run {}: {}", path.string(), std::strerror(errno)));
}

std::string features_text() {
  std::vector<std::string_view> with, without;
  for (const auto& [feature, name] : {std::pair{Feature::kVdb, "OpenVDB (export-vdb, import-vdb)"},
                                      std::pair{Feature::kViewer, "the viewer (view, reconstruct --view)"}})
    (built_with(feature) ? with : without).push_back(name);
  std::string text;
  if (!with.empty()) text = fmt::format("Built with {}", fmt::join(with, " and "));
  if (!without.empty())
    text += fmt::format("{} {}", text.empty() ? "Built without" : ", without", fmt::join(without, " and "));
  return text + ".";
}

namespace {
bool g_quiet = false;

// The state behind terminal_progress: the stage being shown, when it began,
// and what was last drawn. Stages end when the next one begins or when the
// command ends (the destructor), so the last one gets its line too.
class ProgressLine {
 public:
  explicit ProgressLine(bool terminal) : terminal_(terminal) {}
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  // A command that fails says so in one line of its own: the stage it
  // failed in gets no line.
  ~ProgressLine() {
    if (std::uncaught_exceptions() == 0)
      end_stage();
    else if (terminal_ && !stage_.empty())
      std::fputs("\r\x1b[K", stderr);
  }

  void update(std::string_view stage, double fraction) {
    const std::lock_guard lock(mutex_);  // the library may report from worker threads
    const auto now = Clock::now();
    if (stage != stage_) {
      end_stage();
      stage_ = stage;
      begin_ = now;
      drawn_ = {};
    }
    fraction_ = std::clamp(fraction, 0.0, 1.0);
    if (!terminal_ || now - drawn_ < std::chrono::milliseconds(100)) return;  // at most ten redraws a second
    drawn_ = now;
    const double elapsed = std::chrono::duration<double>(now - begin_).count();
    constexpr int kWidth = 24;
    const int filled = static_cast<int>(fraction_ * kWidth);
    std::string eta = "";
    if (fraction_ > 0.02 && fraction_ < 1.0 && elapsed > 0.5)
      eta = fmt::format("  ETA {:.0f} s", elapsed * (1.0 - fraction_) / fraction_);
    std::fprintf(stderr, "\r%-12s [%s%s] %3.0f%%  %.1f s%s\x1b[K", stage_.c_str(), std::string(filled, '#').c_str(),
                 std::string(kWidth - filled, '-').c_str(), fraction_ * 100, elapsed, eta.c_str());
    std::fflush(stderr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  // One line for the stage that ends: rewritten in place on a terminal.
  void end_stage() {
    if (stage_.empty()) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - begin_).count();
    std::fprintf(stderr, "%s%-12s %.2f s\n", terminal_ ? "\r\x1b[K" : "", stage_.c_str(), elapsed);
    std::fflush(stderr);
    stage_.clear();
  }

  bool terminal_;
  std::mutex mutex_;
  std::string stage_;
  Clock::time_point begin_{}, drawn_{};
  double fraction_ = 0;
};
}  // namespace

void set_quiet(bool quiet) { g_quiet = quiet; }

void print_written_volume(const volume::Volume& volume, const std::string& path) {
  const volume::VolumeStats stats = volume::volume_stats(volume);
  const Dims d = volume.dims();
  fmt::print("{}: {} x {} x {} voxels of {:.4g} mm, {} EMPTY, {} UNSEEN, {} SEEN\n", path, d.x, d.y, d.z,
             volume.voxel_size_m() * 1000, stats.empty, stats.unseen, stats.seen);
}

ProgressFn terminal_progress() {
  if (g_quiet) return {};
  auto line = std::make_shared<ProgressLine>(::isatty(STDERR_FILENO) != 0);
  return [line](std::string_view stage, double fraction) { line->update(stage, fraction); };
}

Box parse_box(const std::string& text, const std::string& option) {
  auto fail = [&] { throw InputError(option + ": '" + text + "' is not a box x0:x1,y0:y1,z0:z1 with x0 <= x1 etc."); };
  int v[6];
  std::size_t pos = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const std::size_t comma = axis < 2 ? text.find(',', pos) : text.size();
    if (comma == std::string::npos) fail();
    const std::string_view part(text.data() + pos, comma - pos);
    const std::size_t colon = part.find(':');
    if (colon == std::string_view::npos) fail();
    if (!parse_int(part.substr(0, colon), v[2 * axis]) || !parse_int(part.substr(colon + 1), v[2 * axis + 1])) fail();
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
    const std::string part =
        comma == std::string::npos || pos > text.size() ? std::string() : text.substr(pos, comma - pos);
    const auto [ptr, ec] = std::from_chars(part.data(), part.data() + part.size(), v[i]);
    if (part.empty() || ec != std::errc{} || ptr != part.data() + part.size() || !std::isfinite(v[i]))
      throw InputError(fmt::format("{}: '{}' is not {}", option, text, format));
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

namespace {

// "0.5mm", "2cm", "1m" or a bare number of metres, in metres; none if it is
// not a finite number with one of those units.
std::optional<double> length_m(const std::string& text) {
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
  if (number.empty() || ec != std::errc{} || ptr != number.data() + number.size() || !std::isfinite(value))
    return std::nullopt;
  return value * scale;
}

}  // namespace

std::string length_text(double metres) { return fmt::format("{:g}mm", metres * 1000); }

double parse_length_m(const std::string& text, const std::string& option) {
  const std::optional<double> value = length_m(text);
  if (!value || !(*value > 0))
    throw InputError(option + ": '" + text + "' is not a positive length (e.g. 0.0005 or 0.5mm)");
  return *value;
}

double parse_signed_length_m(const std::string& text, const std::string& option) {
  const std::optional<double> value = length_m(text);
  if (!value) throw InputError(option + ": '" + text + "' is not a finite length (e.g. 0, 2mm or -1mm)");
  return *value;
}

float float_length_m(double value_m, const std::string& text, const std::string& option, double max_m) {
  constexpr double kMinM = 1e-9;
  if (std::abs(value_m) > max_m) throw InputError(fmt::format("{}: '{}' is more than {:g} m", option, text, max_m));
  if (value_m != 0 && std::abs(value_m) < kMinM)
    throw InputError(fmt::format("{}: '{}' is less than {:g} m", option, text, kMinM));
  return static_cast<float>(value_m);
}

std::uint64_t parse_size_bytes(const std::string& text, const std::string& option) {
  std::string lower;
  for (unsigned char c : text)
    if (!std::isspace(c)) lower.push_back(static_cast<char>(std::tolower(c)));
  static const std::pair<const char*, double> kUnits[] = {{"kib", 1024.0},
                                                          {"mib", 1024.0 * 1024},
                                                          {"gib", 1024.0 * 1024 * 1024},
                                                          {"tib", 1024.0 * 1024 * 1024 * 1024},
                                                          {"kb", 1e3},
                                                          {"mb", 1e6},
                                                          {"gb", 1e9},
                                                          {"tb", 1e12},
                                                          {"k", 1e3},
                                                          {"m", 1e6},
                                                          {"g", 1e9},
                                                          {"t", 1e12},
                                                          {"b", 1.0}};
  double scale = 1.0;
  for (const auto& [suffix, factor] : kUnits) {
    const std::size_t n = std::strlen(suffix);
    if (lower.size() > n && lower.compare(lower.size() - n, n, suffix) == 0) {
      lower.resize(lower.size() - n);
      scale = factor;
      break;
    }
  }
  // A size is a whole, positive number of bytes or exactly 0 (no limit):
  // a value that rounds to less than a byte ("0.4B", "1e-10GB") would
  // silently mean no limit, so it is refused, as are signs, NaN and
  // infinities.
  double value = -1;
  const auto [ptr, ec] = std::from_chars(lower.data(), lower.data() + lower.size(), value);
  const double bytes = value * scale;
  const bool is_number = !lower.empty() && lower[0] != '-' && ec == std::errc{} && ptr == lower.data() + lower.size();
  if (!is_number || !(bytes >= 0) || !(bytes < 1.8e19))
    throw InputError(option + ": '" + text + "' is not a size (e.g. 8GB, 512MB, or 0 for no limit)");
  if (bytes > 0 && bytes < 1)
    throw InputError(option + ": '" + text + "' is less than a byte (give at least 1B, or 0 for no limit)");
  return static_cast<std::uint64_t>(std::round(bytes));
}

void MemoryLimit::add_to(CLI::App& app) {
  if (g_setup_limits != nullptr) g_setup_limits->push_back(this);
  app.add_option("--max-memory", text,
                 "refuse work whose memory estimate exceeds this size (8GB, 512MB; 0 = no limit; "
                 "default: half of this machine's memory)");
}

std::uint64_t MemoryLimit::bytes() const {
  if (!text) return default_memory_limit_bytes();
  return parse_size_bytes(*text, "--max-memory");
}

void check_fill_memory(const volume::Volume& volume, const MemoryLimit& limit, std::string_view command) {
  const Dims d = volume.dims();
  check_memory(pipeline::estimate_memory_bytes(volume), limit.bytes(), command,
               fmt::format("a {} x {} x {} grid to fill", d.x, d.y, d.z));
}

std::string with_flag_names(std::string message) {
  // Option fields of the library's structs and the flags that set them;
  // only whole identifiers are replaced.
  static const std::pair<std::string_view, std::string_view> kFields[] = {
      {"max_memory_bytes", "--max-memory"},
      {"voxel_size_m", "--voxel"},
      {"ramp_voxels", "--ramp-voxels"},
      {"ramp_m", "--ramp"},
      {"max_loop_m", "--handle-loop"},
      {"genus_target", "--genus-target"},
      {"continuity", "--cap-continuity"},
      {"carve_margin_voxels", "--carve-margin"},
      {"deep_back_m", "--deep-back"},
      {"margin_voxels", "--margin-voxels"},
      {"bounds_m", "--bounds"},
      {"filler", "--fill"},
      {"threads", "--threads"},
  };
  return rename_fields(std::move(message), kFields);
}

std::pair<int, int> parse_image_size(const std::string& text, const std::string& option) {
  int w = 0, h = 0;
  if (!parse_pair(text, 'x', w, h) || w < 16 || w > 8192 || h < 16 || h > 8192)
    throw InputError(option + ": '" + text + "' is not WxH with each side in [16, 8192] pixels");
  return {w, h};
}

void check_distinct_outputs(std::initializer_list<std::pair<std::string_view, std::filesystem::path>> outputs) {
  for (auto a = outputs.begin(); a != outputs.end(); ++a)
    for (auto b = outputs.begin(); b != a; ++b)
      if (!a->second.empty() && !b->second.empty() && is_same_output(b->second, a->second))
        throw UsageError(fmt::format("{} '{}' and {} '{}' are the same file; each output needs a file of its own",
                                     b->first, b->second.string(), a->first, a->second.string()));
}

void check_output_path(const std::filesystem::path& path, std::string_view option,
                       std::initializer_list<std::string_view> extensions, bool may_create_folders) {
  namespace fs = std::filesystem;
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end())
    throw InputError(
        fmt::format("{}: '{}': the extension must be {}", option, path.string(), fmt::join(extensions, " or ")));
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
    throw IoError(
        fmt::format("{}: '{}': folder '{}' does not exist or is not a folder", option, path.string(), dir.string()));
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw IoError(fmt::format("{}: '{}': folder '{}' is not writable: {}", option, path.string(), dir.string(),
                              std::strerror(errno)));
}

}  // namespace holefill::cli
