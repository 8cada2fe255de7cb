// holefill scan-sim: the virtual scanner. Scans a mesh from N orthographic
// views and writes Stanford-format range scans plus a .conf.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "cli.h"
#include "io/io.h"
#include "mesh/mesh.h"
#include "scan/scan.h"

namespace holefill {
namespace {

struct ScanSimArgs {
  std::string mesh;
  std::string output;
  int views = 8;
  std::string layout = "fibonacci";
  std::string spacing;
  std::string noise;
  std::string misalign;
  std::uint64_t seed = 1;
  bool ascii = false;
  std::vector<std::string> no_data_caps;
  std::string turntable;
  std::string elevation;
};

// Parses "x,y,z,deg": a no-data cap (direction from the object's centre,
// half angle in degrees).
scan::SimOptions::NoDataCap parse_cap(const std::string& text) {
  const cli::Cone cone = cli::parse_cone(text, "--no-data-cap");
  return {.direction = cone.direction, .half_angle_deg = cone.half_angle_deg};
}

// Range noise and misalignment are small: beyond a metre they are no longer
// a scan of the mesh.
constexpr double kMaxNoiseM = 1.0;
constexpr double kMaxMisalignM = 1.0;

// A length that may also be zero ("0" turns noise or misalignment off).
double parse_length_or_zero(const std::string& text, const std::string& option) {
  double value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec == std::errc{} && ptr == text.data() + text.size() && value == 0) return 0;
  return cli::parse_length_m(text, option);
}

const bool kRegistered = cli::register_command(
    {"scan-sim", "Virtual range scanner: Stanford-format scans + .conf of a mesh", [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<ScanSimArgs>();
       app.add_option("MESH", args->mesh, "input mesh (.ply, .obj, .off, .stl)")->required();
       app.add_option("-o,--output", args->output, "output folder (scans.conf, scan_<i>.ply)")->required();
       app.add_option("--views", args->views, "number of scans, [1, 1000] (default 8)");
       app.add_option("--layout", args->layout,
                      "fibonacci (even on the sphere, default) or turntable (ring about +y, "
                      "plus top and bottom; with --turntable no bottom)");
       app.add_option("--turntable", args->turntable,
                      "HEIGHT: the object stands on a table whose top is at its lowest y + HEIGHT (world +y up; "
                      "0, 2mm, -1mm); the table blocks lines of sight and returns no points (default: no table)");
       app.add_option("--elevation", args->elevation,
                      "DEG: --layout turntable's ring views sit DEG above the horizontal (below if negative), "
                      "looking toward the centre, [-89, 89] (default 0)");
       app.add_option("--spacing", args->spacing,
                      "grid spacing, e.g. 0.0005 or 0.5mm (default: bounding box diagonal / 200)");
       app.add_option("--noise", args->noise, "Gaussian range noise sigma, e.g. 0.1mm (default 0)");
       app.add_option("--misalign", args->misalign,
                      "misalignment of the written poses: translation sigma per axis, and a "
                      "rotation sigma that moves the object's extent by as much (default 0)");
       app.add_option("--seed", args->seed, "random seed for noise and misalignment (default 1)");
       app.add_flag("--ascii", args->ascii, "write ascii PLY (default binary little endian)");
       app.add_option("--no-data-cap", args->no_data_caps,
                      "x,y,z,deg: no view returns data where the direction from the object's centre is within "
                      "deg of (x,y,z) (a hole whose true surface is known); repeatable");
       return [args] {
         scan::SimOptions opts;
         if (args->views < 1 || args->views > 1000)
           throw InputError(fmt::format("--views: {} not in [1, 1000]", args->views));
         opts.views = args->views;
         if (args->layout == "fibonacci") {
           opts.layout = scan::ViewLayout::kFibonacci;
         } else if (args->layout == "turntable") {
           opts.layout = scan::ViewLayout::kTurntable;
         } else {
           throw InputError("--layout: '" + args->layout + "' is not fibonacci or turntable");
         }
         if (!args->turntable.empty())
           opts.turntable_height_m = cli::float_length_m(cli::parse_signed_length_m(args->turntable, "--turntable"),
                                                         args->turntable, "--turntable");
         if (!args->elevation.empty()) {
           if (opts.layout != scan::ViewLayout::kTurntable)
             throw InputError("--elevation: applies to --layout turntable only");
           double deg = 0;
           const std::string& e = args->elevation;
           const auto [ptr, ec] = std::from_chars(e.data(), e.data() + e.size(), deg);
           if (ec != std::errc{} || ptr != e.data() + e.size() || !(deg >= -89 && deg <= 89))
             throw InputError("--elevation: '" + e + "' is not a number of degrees in [-89, 89]");
           opts.elevation_deg = static_cast<float>(deg);
         }
         if (!args->spacing.empty())
           opts.spacing_m =
               cli::float_length_m(cli::parse_length_m(args->spacing, "--spacing"), args->spacing, "--spacing");
         if (!args->noise.empty())
           opts.noise_sigma_m =
               cli::float_length_m(parse_length_or_zero(args->noise, "--noise"), args->noise, "--noise", kMaxNoiseM);
         opts.seed = args->seed;
         for (const std::string& cap : args->no_data_caps) opts.no_data_caps.push_back(parse_cap(cap));
         const Mesh mesh = io::read_mesh(args->mesh);
         if (!args->misalign.empty()) {
           const float m = cli::float_length_m(parse_length_or_zero(args->misalign, "--misalign"), args->misalign,
                                               "--misalign", kMaxMisalignM);
           opts.misalign_translation_m = m;
           // A rotation that moves points at the object's half-diagonal by m.
           const auto [lo, hi] = bounding_box(mesh.positions);
           const double radius = mesh.positions.empty() ? 0.0 : norm(hi - lo) / 2;
           opts.misalign_rotation_rad = radius > 0 ? static_cast<float>(m / radius) : 0.0f;
         }
         // A mesh with holes lets the views look through them at its inside:
         // the scans then hold surfaces the object does not have (inward
         // walls, carved interiors), which merge into spurious handles.
         const mesh::TopologyReport topology = mesh::topology_report(mesh);
         if (topology.boundary_loops > 0)
           fmt::print(stderr,
                      "note: {} is open ({} boundary loops): views that look through its holes see its inside; "
                      "close it first for a scan of a solid (holefill fill-fan)\n",
                      args->mesh, topology.boundary_loops);
         const auto scans = scan::simulate(mesh, opts);
         scan::write_scans(args->output, scans, args->ascii ? scan::ScanFormat::kAscii : scan::ScanFormat::kBinary);
         std::size_t points = 0;
         for (const auto& s : scans) points += s.scan.points.size();
         fmt::print("{} scans, {} points -> {}\n", scans.size(), points,
                    (std::filesystem::path(args->output) / "scans.conf").string());
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
