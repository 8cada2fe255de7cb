// holefill align: refine the scans' poses against each other (multi-view
// point-to-plane ICP over a pose graph) and write them as a new .conf.
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "align/align.h"
#include "align_report.h"
#include "cli.h"
#include "scan/scan.h"

namespace holefill {
namespace {

struct AlignArgs {
  std::string conf;
  std::string output;
  std::string fixed;
  std::string initial_distance = "4mm";
  std::string final_distance = "0.5mm";
  std::string sample_spacing = "auto";
  bool measure = false;
  bool json = false;
  int threads = 0;
};

// A scan named by its index in the .conf or by its file name.
int parse_fixed(const std::string& text, const std::vector<scan::ConfEntry>& entries) {
  for (std::size_t i = 0; i < entries.size(); ++i)
    if (entries[i].file.filename().string() == text) return static_cast<int>(i);
  int index = -1;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), index);
  if (ec != std::errc{} || ptr != text.data() + text.size() || index < 0 ||
      static_cast<std::size_t>(index) >= entries.size())
    throw InputError(
        fmt::format("--fixed: '{}' is neither a scan file of the .conf nor an index in [0, {})", text, entries.size()));
  return index;
}

void print_result(const align::AlignResult& r, const std::vector<scan::ConfEntry>& entries, bool refined) {
  std::size_t isolated = 0;
  for (const align::ScanReport& s : r.scans) isolated += s.isolated;
  std::printf("%zu scans; pose graph: %d edges, %d part%s, %zu isolated scan%s", r.scans.size(), r.edges, r.parts,
              r.parts == 1 ? "" : "s", isolated, isolated == 1 ? "" : "s");
  if (refined) std::printf("; %d iterations", r.iterations);
  std::printf("; %.2f s\n", r.seconds);
  std::printf("point-to-plane residual (mm): before median %.3f p90 %.3f (%zu matches)", r.before.median_m * 1e3,
              r.before.p90_m * 1e3, r.before.matches);
  if (refined)
    std::printf(", after median %.3f p90 %.3f (%zu matches)", r.after.median_m * 1e3, r.after.p90_m * 1e3,
                r.after.matches);
  std::printf("\n\nscan %-28s %8s", "file", "samples");
  if (refined) std::printf(" %9s %9s", "moved_mm", "rot_deg");
  std::printf("\n");
  for (std::size_t i = 0; i < r.scans.size(); ++i) {
    const align::ScanReport& s = r.scans[i];
    std::printf("%4zu %-28s %8zu", i, entries[i].file.filename().string().c_str(), s.samples);
    if (refined) std::printf(" %9.4f %9.4f", s.moved_m * 1e3, s.rotated_deg);
    std::printf("%s\n", s.isolated ? "  isolated: overlaps no scan, left as it is" : (s.fixed ? "  fixed" : ""));
  }
  std::printf("\npair      overlap  before_med  before_p90");
  if (refined) std::printf("  after_med  after_p90");
  std::printf("   (mm; pose-graph edges only)\n");
  for (const align::PairReport& p : r.pairs) {
    if (!p.edge) continue;
    std::printf("%3d-%-3d   %6.1f%%  %10.3f  %10.3f", p.a, p.b, 100 * p.overlap, p.before.median_m * 1e3,
                p.before.p90_m * 1e3);
    if (refined) std::printf("  %9.3f  %9.3f", p.after.median_m * 1e3, p.after.p90_m * 1e3);
    std::printf("\n");
  }
}

std::vector<std::string> file_names(const std::vector<scan::ConfEntry>& entries) {
  std::vector<std::string> names;
  names.reserve(entries.size());
  for (const scan::ConfEntry& e : entries) names.push_back(e.file.filename().string());
  return names;
}

const bool kRegistered = cli::register_command(
    {"align", "Refine the scans' poses against each other (multi-view ICP) and write a new .conf",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<AlignArgs>();
       app.add_option("SCANS", args->conf, "scans and their poses (.conf with bmesh lines)")->required();
       app.add_option("-o,--output", args->output, "refined .conf (scan files named relative to it)");
       app.add_option("--fixed", args->fixed, "the scan whose pose is kept: index or file name (default: the first)");
       app.add_option("--initial-distance", args->initial_distance,
                      "first stage's correspondence distance (expected misalignment or more)")
           ->capture_default_str();
       app.add_option("--final-distance", args->final_distance,
                      "last stage's correspondence distance (the distances halve down to it)")
           ->capture_default_str();
       app.add_option("--sample-spacing", args->sample_spacing,
                      "distance between the ICP samples of a scan (auto: about 4000 samples per scan)")
           ->capture_default_str();
       app.add_flag("--measure", args->measure, "only report the residuals of the poses as they are (no -o)");
       app.add_flag("--json", args->json, "print one JSON object instead of the tables");
       app.add_option("--threads", args->threads, "worker threads, >= 0 (default 0: all cores)");
       return [args] {
         if (args->measure == !args->output.empty())
           throw InputError(args->measure ? "--measure writes nothing: drop -o" : "-o: the refined .conf is required");
         if (!args->output.empty()) cli::check_output_path(args->output, "-o", {".conf"}, false);
         align::AlignOptions opts;
         opts.initial_distance_m = cli::parse_length_m(args->initial_distance, "--initial-distance");
         opts.final_distance_m = cli::parse_length_m(args->final_distance, "--final-distance");
         if (args->sample_spacing != "auto")
           opts.sample_spacing_m = cli::parse_length_m(args->sample_spacing, "--sample-spacing");
         if (opts.final_distance_m > opts.initial_distance_m)
           throw InputError(fmt::format("--final-distance: {} is more than --initial-distance {}", args->final_distance,
                                        args->initial_distance));
         if (args->threads < 0) throw InputError(fmt::format("--threads: {} < 0", args->threads));
         opts.threads = args->threads;
         opts.progress = cli::terminal_progress();
         const std::vector<scan::ConfEntry> entries = scan::read_conf(args->conf);
         if (entries.empty()) throw InputError(fmt::format("{}: no bmesh lines", args->conf));
         if (!args->fixed.empty()) opts.fixed_scan = parse_fixed(args->fixed, entries);
         const std::vector<scan::AlignedScan> scans = scan::load_scans(args->conf, {}, opts.progress);

         align::AlignResult result;
         if (args->measure) {
           std::vector<scan::RigidTransform> poses;
           poses.reserve(scans.size());
           for (const scan::AlignedScan& s : scans) poses.push_back(s.to_world);
           result = align::measure_alignment(scans, poses, opts);
         } else {
           result = align::align_scans(scans, opts);
           std::vector<scan::ConfEntry> refined = scan::files_relative_to(entries, args->output);
           for (std::size_t i = 0; i < refined.size(); ++i) refined[i].to_world = result.poses[i];
           scan::write_conf(refined, args->output);
         }
         if (args->json)
           std::cout << cli::align_json(result, file_names(entries), !args->measure).dump(2) << "\n";
         else
           print_result(result, entries, !args->measure);
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
