// holefill jitter: the same scans with every pose moved by a small random
// rigid motion, to measure how much a result depends on the poses (the genus
// of a reconstruction can change with a 0.02 mm jitter).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli.h"
#include "scan/scan.h"

namespace holefill {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxTranslationM = 1.0;  // the largest --translation

struct JitterArgs {
  std::string conf;
  std::string output;
  std::string translation = "0.02mm";
  double rotation_deg = 0.01;
  std::uint64_t seed = 1;
};

const bool kRegistered = cli::register_command(
    {"jitter", "Move every scan's pose by a small random rigid motion (sensitivity to the poses)",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<JitterArgs>();
       app.add_option("SCANS", args->conf, "scans and their poses (.conf with bmesh lines)")->required();
       app.add_option("-o,--output", args->output, "jittered .conf (scan files named relative to it)")->required();
       app.add_option("--translation", args->translation, "standard deviation of the translation, per axis")
           ->capture_default_str();
       app.add_option("--rotation-deg", args->rotation_deg,
                      "standard deviation of the rotation angle about the scans' centre, degrees")
           ->capture_default_str();
       app.add_option("--seed", args->seed, "random seed")->capture_default_str();
       return [args] {
         // A jitter is a small motion: beyond a metre the poses are no
         // longer the scans' poses at all (and beyond float's range, -inf).
         const float translation = cli::float_length_m(cli::parse_length_m(args->translation, "--translation"),
                                                       args->translation, "--translation", kMaxTranslationM);
         if (!(args->rotation_deg >= 0 && args->rotation_deg <= 180))
           throw InputError(fmt::format("--rotation-deg: {} not in [0, 180]", args->rotation_deg));
         cli::check_output_path(args->output, "-o", {".conf"}, false);
         const std::vector<scan::AlignedScan> scans = scan::load_scans(args->conf, {}, cli::terminal_progress());
         // Rotations turn about the centre of the scans' points (world).
         std::vector<Vec3f> world;
         for (const scan::AlignedScan& s : scans)
           for (const Vec3f& p : s.scan.points) world.push_back(s.to_world.to_world(p));
         const auto [lo, hi] = bounding_box(world);
         const Vec3f center = world.empty() ? Vec3f{} : (lo + hi) * 0.5f;
         std::vector<scan::ConfEntry> entries = scan::files_relative_to(scan::read_conf(args->conf), args->output);
         std::mt19937_64 rng(args->seed);
         for (scan::ConfEntry& e : entries)
           e.to_world = scan::compose(
               e.to_world,
               scan::random_motion(center, translation, static_cast<float>(args->rotation_deg * kPi / 180), rng));
         // A pose near float's limits can still leave its range.
         for (const scan::ConfEntry& e : entries) {
           const scan::RigidTransform& t = e.to_world;
           bool finite = std::isfinite(t.t.x) && std::isfinite(t.t.y) && std::isfinite(t.t.z);
           for (float c : t.q) finite = finite && std::isfinite(c);
           if (!finite)
             throw InputError(fmt::format("{}:{}: the pose is not finite once jittered", args->conf, e.line));
         }
         scan::write_conf(entries, args->output);
         std::printf("wrote %s: %zu poses jittered by %.4g mm and %.4g deg (standard deviations), seed %llu\n",
                     args->output.c_str(), entries.size(), translation * 1e3, args->rotation_deg,
                     static_cast<unsigned long long>(args->seed));
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
