// holefill ops: apply a recipe of the thesis operators to a volume.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "cli.h"
#include "fill/fill.h"
#include "ops/ops.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct OpsArgs {
  std::string input;
  std::string output;
  std::string recipe;
  std::optional<std::string> recipe_file;
  std::optional<std::string> box;
  float tolerance_deg = 22.5f;
  int threads = 0;
  bool per_hole = false;
  std::optional<int> hole;
  double min_area_mm2 = 1.0;
  std::optional<int> margin;
  cli::MemoryLimit memory;  // --max-memory
};

// The one memory estimate of `ops`: what applying `steps` (each in its box,
// none = the whole volume) to `vol` holds at its peak. A sweep keeps the
// new lines of its box until it commits them (at most a second copy of the
// volume's lines) and each thread a cache of decoded scanlines (about
// twelve lines of 8-byte elements plus the per-voxel scratch of expand); a
// diffusion holds its box (grown by a voxel) dense, about 10 bytes a voxel
// (ops.h), one step at a time.
std::uint64_t estimate_ops_bytes(const volume::Volume& vol, std::span<const ops::BoxedStep> steps, int threads) {
  const Dims d = vol.dims();
  const std::uint64_t workers = threads > 0 ? static_cast<std::uint64_t>(threads)
                                            : std::max<std::uint64_t>(1, std::thread::hardware_concurrency());
  std::uint64_t diffusion = 0;
  for (const ops::BoxedStep& s : steps) {
    if (!ops::is_diffusion(s.step.op)) continue;
    const Box in = s.box ? intersect(*s.box, Box::of(d)) : Box::of(d);
    if (in.is_empty()) continue;
    // diffuse() holds its box grown by one voxel, clipped to the grid.
    const Box b = intersect({in.x0 - 1, in.x1 + 1, in.y0 - 1, in.y1 + 1, in.z0 - 1, in.z1 + 1}, Box::of(d));
    const auto voxels = static_cast<std::uint64_t>(b.x1 - b.x0 + 1) * static_cast<std::uint64_t>(b.y1 - b.y0 + 1) *
                        static_cast<std::uint64_t>(b.z1 - b.z0 + 1);
    diffusion = std::max(diffusion, 10 * voxels);
  }
  constexpr std::uint64_t kBytesPerCachedVoxel = 12 * sizeof(volume::Element) + 16;
  return 2 * static_cast<std::uint64_t>(vol.memory_bytes()) +
         workers * kBytesPerCachedVoxel * static_cast<std::uint64_t>(d.x) + diffusion;
}

void check_ops_memory(const volume::Volume& vol, std::span<const ops::BoxedStep> steps, int threads,
                      std::uint64_t limit, std::string_view what) {
  const Dims d = vol.dims();
  check_memory(estimate_ops_bytes(vol, steps, threads), limit, what,
               fmt::format("{} step(s) on a {} x {} x {} volume of {}", steps.size(), d.x, d.y, d.z,
                           format_bytes(vol.memory_bytes())));
}

std::vector<ops::BoxedStep> boxed(std::span<const ops::Step> steps, std::optional<Box> box) {
  std::vector<ops::BoxedStep> out;
  for (const ops::Step& s : steps) out.push_back({s, box});
  return out;
}

// The boxes of the holes the default cut would close (fill::find_holes on a
// filled copy), each grown by `margin` voxels and clipped to the volume:
// every hole of at least min_area_mm2, or only hole `only`.
std::vector<std::pair<int, Box>> hole_boxes(const volume::Volume& vol, double min_area_mm2, std::optional<int> only,
                                            int margin) {
  volume::Volume filled = vol;
  fill::fill_mincut(filled, {.progress = cli::terminal_progress()});
  const std::vector<fill::Hole> holes = fill::find_holes(filled);
  if (only && (*only < 0 || static_cast<std::size_t>(*only) >= holes.size()))
    throw InputError(
        fmt::format("--hole: {} is not a hole id; the volume has {} hole(s), ids 0 to {} "
                    "(holefill holes lists them)",
                    *only, holes.size(), static_cast<int>(holes.size()) - 1));
  std::vector<std::pair<int, Box>> boxes;
  for (const fill::Hole& h : holes) {
    if (only ? h.id != *only : h.area_m2 * 1e6 < min_area_mm2) continue;
    const Box grown{h.box.x0 - margin, h.box.x1 + margin, h.box.y0 - margin,
                    h.box.y1 + margin, h.box.z0 - margin, h.box.z1 + margin};
    boxes.emplace_back(h.id, intersect(grown, Box::of(vol.dims())));
  }
  return boxes;
}

const bool kRegistered = cli::register_command(
    {"ops", "Apply the operators (" + ops::operator_names() + ") to a volume (.hfv), optionally in a box",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<OpsArgs>();
       app.add_option("IN", args->input, "input volume (.hfv, or VRIP's .vri)")->required();
       app.add_option("-o,--output", args->output, "output volume (.hfv)")->required();
       app.add_option(
           "--ops", args->recipe,
           "recipe of OP[:N] steps, e.g. erode:2,dilate:2,expand:1 (N sweeps); diffuse:N spreads the distance N "
           "voxels into the unseen space, diffuse-normal:N likewise along the tangent planes of the seen normals; OP "
           "is one of " +
               ops::operator_names());
       app.add_option("--recipe", args->recipe_file,
                      "recipe file: one step a line, OP:N [box=x0:x1,y0:y1,z0:z1] (what `holefill view` exports)");
       app.add_option("--box", args->box, "x0:x1,y0:y1,z0:z1: only these voxels may change (inclusive)");
       app.add_option("--tolerance", args->tolerance_deg,
                      "expand: max deviation from 90 degrees, in (0, 90] (default 22.5)");
       app.add_option("--threads", args->threads, "threads, 0 = all cores (default 0)");
       app.add_flag("--per-hole", args->per_hole,
                    "apply the recipe to each hole's box separately (the holes of `holefill holes`), so that one "
                    "hole's fill cannot pull on another's");
       app.add_option("--hole", args->hole, "with --per-hole: only the hole with this id");
       app.add_option("--min-area", args->min_area_mm2, "with --per-hole: holes of at least this area, mm^2")
           ->capture_default_str();
       app.add_option("--margin", args->margin,
                      "with --per-hole: voxels added round each hole's box (default: the recipe's sweeps)");
       args->memory.add_to(app);
       return [args] {
         const std::uint64_t limit = args->memory.bytes();
         if (args->recipe_file.has_value() == !args->recipe.empty())
           throw InputError("ops: give either --ops RECIPE or --recipe FILE");
         if (args->recipe_file) {
           if (args->box || args->per_hole || args->hole)
             throw InputError("--recipe: the file gives each step's box; --box and --per-hole do not apply");
           if (!(args->tolerance_deg > 0 && args->tolerance_deg <= 90))
             throw InputError(fmt::format("--tolerance: {} not in (0, 90] degrees", args->tolerance_deg));
           if (args->threads < 0) throw InputError("--threads: " + std::to_string(args->threads) + " < 0");
           const std::vector<char> bytes = read_file_bytes(*args->recipe_file);
           const std::vector<ops::BoxedStep> steps =
               ops::parse_recipe_file({bytes.data(), bytes.size()}, *args->recipe_file);
           volume::Volume vol = volume::read_volume(args->input);
           check_ops_memory(vol, steps, args->threads, limit, "ops");
           const std::int64_t changed =
               ops::apply_recipe(vol, steps, {.expand_tolerance_deg = args->tolerance_deg, .threads = args->threads});
           fmt::print("{} step(s), {} voxels changed\n", steps.size(), changed);
           volume::write_volume(vol, args->output);
           return 0;
         }
         std::vector<ops::Step> steps;
         try {
           steps = ops::parse_recipe(args->recipe);
         } catch (const InputError& e) {
           // The library names the recipe and the step; the user needs the option too.
           throw InputError(std::string("--ops: ") + e.what());
         }
         if (!(args->tolerance_deg > 0 && args->tolerance_deg <= 90))
           throw InputError(fmt::format("--tolerance: {} not in (0, 90] degrees", args->tolerance_deg));
         if (args->threads < 0) throw InputError("--threads: " + std::to_string(args->threads) + " < 0");
         volume::Volume vol = volume::read_volume(args->input);
         ops::SweepOptions opts{.expand_tolerance_deg = args->tolerance_deg, .threads = args->threads};
         if (args->box) {
           const Box box = cli::parse_box(*args->box, "--box");
           const Dims d = vol.dims();
           if (intersect(box, Box::of(d)).is_empty())
             throw InputError("--box: '" + *args->box + "' does not meet the volume (dims " + std::to_string(d.x) +
                              "x" + std::to_string(d.y) + "x" + std::to_string(d.z) + ")");
           opts.box = box;
         }
         if (args->per_hole || args->hole) {
           if (args->box) throw InputError("--per-hole: give either --box or --per-hole, not both");
           if (!(args->min_area_mm2 >= 0)) throw InputError(fmt::format("--min-area: {} < 0", args->min_area_mm2));
           if (args->margin && (*args->margin < 0 || *args->margin > volume::kMaxDimension))
             throw InputError(fmt::format("--margin: {} not in [0, {}]", *args->margin, volume::kMaxDimension));
           int sweeps = 0;
           for (const ops::Step& step : steps) sweeps += step.sweeps;
           cli::check_fill_memory(vol, args->memory, "ops --per-hole");
           const auto boxes = hole_boxes(vol, args->min_area_mm2, args->hole, args->margin.value_or(sweeps));
           for (const auto& [id, box] : boxes)
             check_ops_memory(vol, boxed(steps, box), args->threads, limit, "ops --per-hole");
           std::int64_t total = 0;
           for (const auto& [id, box] : boxes) {
             opts.box = box;
             const std::int64_t changed = ops::apply_recipe(vol, steps, opts);
             fmt::print("hole {:<4} box {}:{},{}:{},{}:{}  {:>10} voxels changed\n", id, box.x0, box.x1, box.y0, box.y1,
                        box.z0, box.z1, changed);
             total += changed;
           }
           fmt::print("{} hole(s), {} voxels changed\n", boxes.size(), total);
           volume::write_volume(vol, args->output);
           return 0;
         }
         check_ops_memory(vol, boxed(steps, opts.box), args->threads, limit, "ops");
         std::int64_t total = 0;
         const auto start = std::chrono::steady_clock::now();
         for (const ops::Step& step : steps) {
           const auto t0 = std::chrono::steady_clock::now();
           const ops::StepResult r = ops::apply_step(vol, step, opts);
           const std::int64_t changed = r.voxels_changed;
           std::string detail;
           if (r.solve)
             detail = fmt::format("  ({} iterations, residual {:.1e}{})", r.solve->iterations, r.solve->residual,
                                  r.solve->converged ? "" : ", not converged");
           const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0;
           fmt::print("{:<14} {:>12} voxels changed  {:8.3f} s{}\n", ops::format_recipe({&step, 1}), changed,
                      dt.count(), detail);
           total += changed;
         }
         const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - start;
         fmt::print("{:<14} {:>12} voxels changed  {:8.3f} s\n", "total", total, dt.count());
         volume::write_volume(vol, args->output);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
