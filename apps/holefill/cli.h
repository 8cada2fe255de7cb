#pragma once
// The holefill command line: each subcommand lives in its own cmd_<name>.cpp
// and registers itself at static-initialisation time:
//
//   const bool kRegistered = cli::register_command({"stats", "Topology report of a mesh",
//       [](CLI::App& app) -> cli::RunFn {
//         auto args = std::make_shared<Args>();
//         app.add_option("MESH", args->mesh, "input mesh (PLY)")->required();
//         return [args] { ...; return 0; };
//       }});
//
// The run function returns the exit status; it may throw holefill's errors,
// which main() turns into one line on stderr and a distinct status:
// InputError 2, IoError 3, NumericError 4, anything else 5; usage errors 1.
#include <CLI/CLI.hpp>

#include <array>
#include <charconv>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/core.h"

namespace holefill::volume {
class Volume;
}

namespace holefill::cli {

using RunFn = std::function<int()>;

struct Command {
  std::string name;
  std::string description;
  // Adds the command's options to `app` and returns the function to run.
  std::function<RunFn(CLI::App& app)> setup;
};

bool register_command(Command command);
const std::vector<Command>& commands();

// Progress on stderr. On a terminal one rewritten line per stage, with a
// bar, the share done, the seconds so far and an estimate of those left
// ("merge  [##########--------------]  42%  1.3 s  ETA 2 s"), left as
// "merge  3.10 s" when the stage ends; elsewhere only that last line per
// stage. Nothing after set_quiet(true) (the --quiet flag).
ProgressFn terminal_progress();
void set_quiet(bool quiet);

// The line the importers print for the volume they wrote to `path`:
// "PATH: X x Y x Z voxels of V mm, N EMPTY, N UNSEEN, N SEEN".
void print_written_volume(const volume::Volume& volume, const std::string& path);

// Parses "x0:x1,y0:y1,z0:z1" (inclusive voxel bounds); InputError naming
// `option` otherwise.
Box parse_box(const std::string& text, const std::string& option);

// Parses `count` comma-separated finite numbers; InputError "OPTION: 'TEXT'
// is not FORMAT" otherwise (`format` says what was expected, e.g.
// "x,y,z,degrees").
std::vector<float> parse_numbers(const std::string& text, std::size_t count, const std::string& option,
                                 std::string_view format);

// A cone of directions: "x,y,z,deg" (an axis, not zero, and a half angle
// in (0, 180] degrees); InputError naming `option` otherwise.
struct Cone {
  Vec3f direction;
  float half_angle_deg = 0;
};
Cone parse_cone(const std::string& text, const std::string& option);

// Parses "x0,y0,z0,x1,y1,z1" (a world box in metres, min corner then max
// corner, min below max on every axis); InputError naming `option`.
std::array<Vec3f, 2> parse_bounds(const std::string& text, const std::string& option);

// Parses a length in metres: "0.0005", "0.5mm", "2cm", "1m"; InputError
// naming `option` if not a positive finite length.
double parse_length_m(const std::string& text, const std::string& option);
// A length as the flags take it, in millimetres: 0.002 -> "2mm" (the
// defaults the help prints, from the library's option structs).
std::string length_text(double metres);
// The same, of any sign or zero ("0", "2mm", "-1mm"); InputError naming
// `option` if not a finite length.
double parse_signed_length_m(const std::string& text, const std::string& option);

// `value_m`, the length that `text` (the value of `option`) gave, as the
// float the library takes, if it is 0 or its magnitude is in [1 nm,
// `max_m`]: beyond, a float is infinite or the value is no sane length for
// the option; below, it rounds to 0 or means nothing to a scanner.
// InputError naming `option` and `text` otherwise.
float float_length_m(double value_m, const std::string& text, const std::string& option, double max_m = 1e6);

// Splits "A<sep>B" into two numbers; false if that is not what `text` is.
template <typename T>
bool parse_pair(std::string_view text, char sep, T& a, T& b) {
  const std::size_t at = text.find(sep);
  if (at == std::string_view::npos) return false;
  auto parse = [](std::string_view s, T& v) {
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return !s.empty() && ec == std::errc{} && ptr == s.data() + s.size();
  };
  return parse(text.substr(0, at), a) && parse(text.substr(at + 1), b);
}

// Parses an image size "WxH", each side in [16, 8192] pixels; InputError
// naming `option` otherwise.
std::pair<int, int> parse_image_size(const std::string& text, const std::string& option);

// Checks, before the long work, that `path` (the value of `option`) can be
// written: its extension is one of `extensions` (lower case, with the dot;
// matched case-insensitively) and it is not a folder. Its folder must exist
// and be writable, or with `may_create_folders` its nearest existing
// ancestor must be a writable folder (nothing is created here, so a run that
// fails later leaves no empty folders). InputError for the extension,
// IoError for the folder, both naming the option and the path.
void check_output_path(const std::filesystem::path& path, std::string_view option,
                       std::initializer_list<std::string_view> extensions, bool may_create_folders);

// A usage error found after parsing (two flags that contradict each
// other): main() prints it as a parse error and exits 1.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The optional parts of a build (cmake/features.cmake: HOLEFILL_WITH_VDB,
// HOLEFILL_WITH_VIEWER). A build without one still lists the commands that
// need it; run, they refuse with missing_feature, exit 1.
enum class Feature { kVdb, kViewer };
bool built_with(Feature feature);
// Throws UsageError "WHAT: this build has no OpenVDB support (configure
// with -DHOLEFILL_WITH_VDB=ON)", or "... has no viewer ...": `what` is the
// command, or the command and the flag ("reconstruct --view"). Declared to
// return the command's exit status so that a run function can return it.
[[noreturn]] int missing_feature(Feature feature, std::string_view what);
// Returns if this build has `feature`, else missing_feature; called before
// any work.
void require(Feature feature, std::string_view what);
// The command line main() was given, kept for run_tool.
void set_command_line(int argc, char** argv);
// Runs the command line main() was given in the program `tool` that sits
// beside this one (/proc/self/exe's folder), in place of this process: the
// tool's output and exit status are the command's. holefill runs the
// commands that need OpenVDB this way, in holefill-vdb, so that no other
// command loads OpenVDB's library (about 29 MB of every run's memory).
// Returns only to throw IoError when the tool cannot be started.
[[noreturn]] int run_tool(std::string_view tool);

// The line `holefill --help` ends with: the optional parts this build has
// and has not, with the commands that need them.
std::string features_text();

// Checks, before the work, that the outputs of one command are distinct
// files (is_same_output): each pair is an option and its path; empty paths
// are skipped. UsageError naming both options and paths otherwise.
void check_distinct_outputs(std::initializer_list<std::pair<std::string_view, std::filesystem::path>> outputs);

// The memory limit every command that can allocate a lot takes:
// --max-memory SIZE ("8GB", "512MB", "2.5GiB", a plain number of bytes, or
// 0 for no limit); by default half of available_memory_bytes(). Work whose
// estimate exceeds it is refused before it starts (exit 6). A limit added
// while a command is set up is parsed before that command runs, so a bad
// size is refused (exit 2) whatever the command would have done first. The
// object must live as long as the command's run function (in its args).
struct MemoryLimit {
  std::optional<std::string> text;  // as given; none = the default ('' is not a size)
  void add_to(CLI::App& app);
  // The limit in bytes (0 = none); InputError naming --max-memory for a
  // value that is not a size.
  std::uint64_t bytes() const;
};
// ResourceError (naming `command` and the grid) unless the fill of
// `volume` and the stages after it (pipeline::estimate_memory_bytes) fit
// within `limit`.
void check_fill_memory(const volume::Volume& volume, const MemoryLimit& limit, std::string_view command);
// Parses a size in bytes with an optional unit (B, kB, MB, GB, TB and the
// binary KiB, MiB, GiB, TiB; case-insensitive): a positive number of at
// least one byte (rounded to whole bytes), or exactly 0 (no limit). The one
// size parser of the command line. InputError naming `option` for anything
// else: empty, a sign, NaN, an infinity, an unknown unit, or less than a
// byte ("0.4B", "1e-10GB").
std::uint64_t parse_size_bytes(const std::string& text, const std::string& option);

// `message` (a library error) with the names of option fields replaced by
// the flags that set them ("max_memory_bytes" -> "--max-memory"), where a
// field stands as a word of its own (not inside a path or a flag).
std::string with_flag_names(std::string message);

}  // namespace holefill::cli
