// holefill merge: aligned range scans (.conf) to a three-state volume (.hfv),
// VRIP-style, with space carving.
#include <fmt/format.h>

#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "align/align.h"
#include "align_report.h"
#include "cli.h"
#include "merge/merge.h"
#include "merge_flags.h"
#include "pipeline/pipeline.h"
#include "scan/scan.h"
#include "volume/volume.h"

namespace holefill {
namespace {

struct MergeArgs {
  std::string conf;
  std::string output;
  std::string voxel;
  cli::MergeFlags merge;  // the same flags and defaults as reconstruct
  float margin_voxels = merge::MergeOptions{}.margin_voxels;
  std::string bounds;
  int threads = 0;
  cli::MemoryLimit memory;  // --max-memory
};

const bool kRegistered = cli::register_command(
    {"merge", "Merge aligned range scans into a volume (VRIP-style, with space carving)",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<MergeArgs>();
       app.add_option("SCANS", args->conf, "scans and their poses (.conf with bmesh lines)")->required();
       app.add_option("-o,--output", args->output, "output volume (.hfv)")->required();
       app.add_option("--voxel", args->voxel, "voxel edge: metres, or with a unit (0.5mm, 1cm)")->required();
       args->merge.add_to(app);
       app.add_option("--margin-voxels", args->margin_voxels,
                      "voxels added around the scans' bounding box, >= 0 (default 4)");
       app.add_option("--bounds", args->bounds,
                      "world box to merge, x0,y0,z0,x1,y1,z1 in metres (default: the scans' box plus the margin)");
       app.add_option("--threads", args->threads, "worker threads, >= 0 (default 0: all cores)");
       args->memory.add_to(app);
       return [args] {
         if (!(args->margin_voxels >= 0) || !std::isfinite(args->margin_voxels))
           throw InputError(fmt::format("--margin-voxels: {} is not a finite number >= 0", args->margin_voxels));
         if (args->threads < 0) throw InputError(fmt::format("--threads: {} < 0", args->threads));
         pipeline::ReconstructOptions flags;
         flags.voxel_size_m = cli::parse_length_m(args->voxel, "--voxel");
         args->merge.apply(flags);
         merge::MergeOptions opts = pipeline::merge_options_for(flags);
         opts.margin_voxels = args->margin_voxels;
         if (!args->bounds.empty()) opts.bounds_m = cli::parse_bounds(args->bounds, "--bounds");
         opts.threads = args->threads;
         opts.max_memory_bytes = args->memory.bytes();
         opts.progress = cli::terminal_progress();

         flags.threads = args->threads;
         flags.progress = opts.progress;

         const auto start = std::chrono::steady_clock::now();
         std::vector<scan::AlignedScan> scans = scan::load_scans(args->conf, {}, opts.progress);
         const auto loaded = std::chrono::steady_clock::now();
         // The volume carries the merge's weak-evidence mask, which the file keeps.
         const pipeline::MergedScans merged_scans =
             pipeline::align_and_merge(scans, pipeline::align_options_for(flags), opts);
         const volume::Volume& vol = merged_scans.volume;
         const auto merged = std::chrono::steady_clock::now();
         volume::write_volume(vol, args->output);
         const auto written = std::chrono::steady_clock::now();

         auto seconds = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
         const volume::VolumeStats stats = volume::volume_stats(vol);
         const Dims d = vol.dims();
         const double total = static_cast<double>(d.count());
         std::printf("%zu scans, voxel %g mm, ramp %g voxels, carving %s\n", scans.size(), opts.voxel_size_m * 1000.0,
                     opts.ramp_voxels, opts.carve ? "on" : "off");
         std::printf("dims %d x %d x %d (%lld voxels)\n", d.x, d.y, d.z, static_cast<long long>(d.count()));
         std::printf("EMPTY %lld (%.1f%%)  UNSEEN %lld (%.1f%%)  SEEN %lld (%.1f%%)\n",
                     static_cast<long long>(stats.empty), 100.0 * stats.empty / total,
                     static_cast<long long>(stats.unseen), 100.0 * stats.unseen / total,
                     static_cast<long long>(stats.seen), 100.0 * stats.seen / total);
         if (merged_scans.alignment) std::printf("%s\n", cli::align_summary(*merged_scans.alignment).c_str());
         std::printf("time: load %.2f s, align %.2f s, merge %.2f s, write %.2f s\n", seconds(start, loaded),
                     merged_scans.align_s, merged_scans.merge_s, seconds(merged, written));
         std::printf("%s: %.2f MB (%.2f MB in memory)\n", args->output.c_str(),
                     static_cast<double>(std::filesystem::file_size(args->output)) / 1e6,
                     static_cast<double>(stats.memory_bytes) / 1e6);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
