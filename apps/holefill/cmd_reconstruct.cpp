// holefill reconstruct: the whole pipeline, scans to a closed mesh.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "align_report.h"
#include "bricks/bricks.h"
#include "cli.h"
#include "core/stopwatch.h"
#include "dask_bricks.h"
#include "handles_report.h"
#include "io/io.h"
#include "merge_flags.h"
#include "ops/ops.h"
#include "pipeline/pipeline.h"
#include "render/render.h"
#include "report.h"
#include "serve_view.h"
#include "volume/volume.h"

namespace holefill {
namespace {

// Seconds of the work the command does itself, after the pipeline.
struct OutputTimings {
  double picture_s = 0, write_s = 0;
  std::uint64_t picture_pixels = 0, written_bytes = 0;
};

// --handle-method's names, in the order the error lists them.
constexpr std::pair<std::string_view, handles::HandleMethod> kHandleMethods[] = {
    {"thinning", handles::HandleMethod::kThinning},
    {"reeb", handles::HandleMethod::kReebSweep},
    {"both", handles::HandleMethod::kBoth},
    {"mesh-loops", handles::HandleMethod::kMeshLoops},
    {"all", handles::HandleMethod::kAll}};

std::string_view method_name(handles::HandleMethod method) {
  for (const auto& [name, m] : kHandleMethods)
    if (m == method) return name;
  return "?";
}

handles::HandleMethod parse_handle_method(const std::string& text) {
  std::string names;
  for (const auto& [name, method] : kHandleMethods) {
    if (text == name) return method;
    names += (names.empty() ? "" : ", ") + std::string(name);
  }
  throw InputError("--handle-method: '" + text + "' is not one of " + names);
}

struct Args {
  std::string conf;
  std::string output;
  std::string voxel = "0.5mm";
  std::string recipe{pipeline::kDefaultRecipe};
  std::string fill = "cut";
  std::string picture;
  std::string picture_size = "800x800";
  std::string keep_volume;
  bool view = false;
  int view_port = 0;
  cli::MergeFlags merge;
  std::size_t min_component_faces = 0;
  std::string handle_loop = cli::length_text(pipeline::ReconstructOptions{}.handles.max_loop_m);
  bool no_handle_removal = false;
  bool explain_handles = false;
  std::optional<std::int64_t> genus_target;
  bool keep_components = false;
  std::string handle_repair = "both";
  std::string handle_method{method_name(pipeline::ReconstructOptions{}.handles.method)};
  std::string caps = "smooth";
  int cap_continuity = pipeline::ReconstructOptions{}.caps.continuity;
  bool evaluate = false;
  std::string bounds;
  bool json = false;
  bool profile = false;
  int threads = 0;
  cli::MemoryLimit memory;  // --max-memory
  int bricks = 0;           // 0 = one process (no Dask)
  cli::DaskOptions dask;
  std::string work_dir;
};

// The bundled bunny: data/bunny/scans/bun.conf below the working folder or
// next to the build folder that holds this binary.
std::filesystem::path bundled_bunny() {
  std::filesystem::path relative = "data/bunny/scans/bun.conf";
  if (std::filesystem::exists(relative)) return relative;
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (auto dir = exe.parent_path(); !dir.empty() && dir != dir.root_path(); dir = dir.parent_path())
      if (std::filesystem::exists(dir / relative)) return dir / relative;
  }
  throw InputError("reconstruct: no SCANS.conf given and the bundled " + relative.string() + " was not found");
}

// Creates the folder of `path`; filesystem errors become IoError naming the
// option and the path (exit status 3, not an internal error).
void create_parent(const std::filesystem::path& path, std::string_view option) {
  if (!path.has_parent_path()) return;
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  if (ec)
    throw IoError(fmt::format("{}: '{}': cannot create folder '{}': {}", option, path.string(),
                              path.parent_path().string(), ec.message()));
}

// What each stage did and how fast, for --profile and --json.
std::vector<cli::StageProfile> stage_profile(const pipeline::ReconstructResult& r, const OutputTimings& out) {
  const auto& t = r.timings;
  const double voxels = static_cast<double>(r.merged.empty + r.merged.unseen + r.merged.seen);
  const double faces = static_cast<double>(r.mesh.face_count());
  std::vector<cli::StageProfile> rows{
      {"load", t.load_s, static_cast<double>(r.scan_points), "points"},
      {"merge", t.merge_s, voxels, "voxels"},
      {"stats", t.stats_s, static_cast<double>(r.merged.runs), "runs"},
      {"ops", t.ops_s, voxels, "voxels"},
      {"fill", t.fill_s, r.cut ? static_cast<double>(r.cut->unseen) : voxels, r.cut ? "UNSEEN voxels" : "voxels"},
      {"handles", t.handles_s, voxels, "voxels"},
      {"extract", t.extract_s, faces, "triangles"},
      {"caps", t.caps_s, r.caps ? static_cast<double>(r.caps->cap_vertices) : 0.0, "cap vertices"},
      {"report", t.report_s, faces, "triangles"},
      {"picture", out.picture_s, static_cast<double>(out.picture_pixels), "pixels"},
      {"write", out.write_s, static_cast<double>(out.written_bytes), "bytes"}};
  if (r.alignment) rows.insert(rows.begin() + 1, {"align", t.align_s, static_cast<double>(r.scan_points), "points"});
  if (t.fan_s > 1e-3) rows.push_back({"fan", t.fan_s, faces, "triangles"});
  if (t.eval_s > 0) rows.push_back({"eval", t.eval_s, static_cast<double>(r.scan_points), "points"});
  return rows;
}

// Every cap as smooth_caps shaped it, largest first.
nlohmann::json caps_json(const std::vector<fill::CapReport>& caps) {
  nlohmann::json list = nlohmann::json::array();
  for (const fill::CapReport& c : caps) {
    const char* shape = c.shape == fill::CapShape::kPlanar   ? "planar"
                        : c.shape == fill::CapShape::kCurved ? "curved"
                                                             : "flat fallback";
    list.push_back({{"id", c.id},
                    {"shape", shape},
                    {"reason", c.reason},
                    {"center_m", {c.center_m.x, c.center_m.y, c.center_m.z}},
                    {"area_m2", c.area_m2},
                    {"vertices", c.vertices},
                    {"rim_radius_m", c.rim_radius_m},
                    {"rim_rms_m", c.rim_rms_m},
                    {"rim_angle_deg", c.rim_angle_deg},
                    {"turn", c.turn},
                    {"max_move_m", c.max_move_m}});
  }
  return list;
}

nlohmann::json result_json(const pipeline::ReconstructResult& r, const Args& args, double voxel_m,
                           const OutputTimings& out, const cli::BrickFigures* bricks) {
  nlohmann::json j;
  j["conf"] = args.conf;
  j["output"] = args.output;
  j["picture"] = args.picture;
  j["voxel_m"] = voxel_m;
  j["recipe"] = args.recipe;
  j["fill"] = args.fill;
  j["scans"] = r.scans;
  j["scan_points"] = r.scan_points;
  j["ramp_voxels"] = r.ramp_voxels;
  j["merged"] = {{"empty", r.merged.empty},
                 {"unseen", r.merged.unseen},
                 {"seen", r.merged.seen},
                 {"memory_bytes", r.merged.memory_bytes}};
  j["ops_changed_voxels"] = r.ops_changed_voxels;
  j["cut_outside_voxels"] = r.cut_outside_voxels;
  const auto& t = r.timings;
  j["seconds"] = {{"load", t.load_s},       {"align", t.align_s},
                  {"merge", t.merge_s},     {"stats", t.stats_s},
                  {"ops", t.ops_s},         {"fill", t.fill_s},
                  {"handles", t.handles_s}, {"extract", t.extract_s},
                  {"caps", t.caps_s},       {"fan", t.fan_s},
                  {"report", t.report_s},   {"total", t.total_s},
                  {"eval", t.eval_s},       {"picture", out.picture_s},
                  {"write", out.write_s},   {"wall", t.total_s + t.eval_s + out.picture_s + out.write_s}};
  nlohmann::json profile = nlohmann::json::array();
  for (const cli::StageProfile& row : stage_profile(r, out))
    profile.push_back({{"stage", row.stage},
                       {"seconds", row.seconds},
                       {"work", row.work},
                       {"unit", row.unit},
                       {"per_second", row.seconds > 0 ? row.work / row.seconds : 0.0}});
  j["profile"] = profile;
  j["peak_rss_mb"] = t.peak_rss_mb;
  if (r.cut)
    j["cut"] = {{"unseen", r.cut->unseen},
                {"nodes", r.cut->nodes},
                {"coarse_nodes", r.cut->coarse_nodes},
                {"coarse_factor", r.cut->coarse_factor},
                {"outside", r.cut->outside},
                {"cut_faces", r.cut->cut_faces},
                {"graph_bytes", r.cut->graph_bytes},
                {"seconds",
                 {{"coarse", r.cut->coarse_s},
                  {"build", r.cut->build_s},
                  {"flow", r.cut->flow_s},
                  {"relabel", r.cut->relabel_s}}}};
  if (r.handles) j["handles"] = cli::removal_json(*r.handles, voxel_m);
  if (r.alignment) j["align"] = cli::align_json(*r.alignment, {}, true);
  if (r.caps)
    j["caps"] = {{"caps", r.caps->caps},
                 {"cap_vertices", r.caps->cap_vertices},
                 {"pinned_vertices", r.caps->pinned_vertices},
                 {"kept_caps", r.caps->kept_caps},
                 {"planar_caps", r.caps->planar_caps},
                 {"curved_caps", r.caps->curved_caps},
                 {"max_move_m", r.caps->max_move_m},
                 {"list", caps_json(r.caps->list)}};
  if (r.caps_volume)
    j["kept_volume_caps"] = {{"caps", r.caps_volume->caps},
                             {"derived_voxels", r.caps_volume->derived_voxels},
                             {"made_inside", r.caps_volume->made_inside},
                             {"made_outside", r.caps_volume->made_outside},
                             {"reverted_voxels", r.caps_volume->reverted_voxels},
                             {"caps_kept_flat", r.caps_volume->caps_kept_flat}};
  if (bricks)
    j["bricks"] = {{"count", bricks->seconds.size()},
                   {"scheduler", args.dask.scheduler},
                   {"seconds", {{"plan", bricks->plan_s}, {"run", bricks->run_s}, {"assemble", bricks->assemble_s}}},
                   {"brick_seconds", bricks->seconds},
                   {"brick_worker", bricks->worker},
                   {"worker_peak_mb", bricks->worker_peak_mb}};
  j["topology"] = cli::report_json(r.report);
  if (r.scan_to_mesh)
    j["scan_to_mesh_m"] = {{"mean", r.scan_to_mesh->mean_m},
                           {"p90", r.scan_to_mesh->p90_m},
                           {"p99", r.scan_to_mesh->p99_m},
                           {"max", r.scan_to_mesh->max_m}};
  if (r.invented)
    j["invented"] = {
        {"area_m2", r.invented->area_m2}, {"invented_m2", r.invented->invented_m2}, {"fraction", r.invented->fraction}};
  return j;
}

// The pipeline's options from the flags; InputError naming the flag.
pipeline::ReconstructOptions options_from(const Args& a, double voxel_m) {
  pipeline::ReconstructOptions opts;
  opts.voxel_size_m = voxel_m;
  a.merge.apply(opts);
  opts.recipe = a.recipe;
  opts.filler = pipeline::parse_filler(a.fill);
  opts.min_component_faces = a.min_component_faces;
  opts.handles.max_loop_m = cli::parse_length_m(a.handle_loop, "--handle-loop");
  opts.remove_handles = !a.no_handle_removal;
  opts.handles.explain_kept = a.explain_handles;
  opts.handles.genus_target = a.genus_target;  // the handle stage checks it is >= 0
  if (a.keep_components) opts.handles.min_piece_fraction = 0;
  if (a.handle_repair != "both" && a.handle_repair != "fill" && a.handle_repair != "cut")
    throw InputError("--handle-repair: '" + a.handle_repair + "' is not one of both, fill, cut");
  opts.handles.allow_fill = a.handle_repair != "cut";
  opts.handles.allow_cut = a.handle_repair != "fill";
  opts.handles.method = parse_handle_method(a.handle_method);
  if (a.caps != "smooth" && a.caps != "curved" && a.caps != "flat")
    throw InputError("--caps: '" + a.caps + "' is not one of smooth, curved, flat");
  opts.smooth_caps = a.caps != "flat";
  opts.caps.rule = a.caps == "curved" ? fill::CapRule::kCurved : fill::CapRule::kAuto;
  opts.caps.continuity = a.cap_continuity;  // smooth_caps' options are checked before the merge
  if (!a.bounds.empty()) opts.bounds_m = cli::parse_bounds(a.bounds, "--bounds");
  opts.keep_volume = !a.keep_volume.empty() || a.view;
  if (a.view_port < 0 || a.view_port > 65535)
    throw InputError(fmt::format("--view-port: {} not in [0, 65535]", a.view_port));
  opts.evaluate = a.evaluate;
  opts.threads = a.threads;
  opts.max_memory_bytes = a.memory.bytes();
  opts.progress = cli::terminal_progress();
  return opts;
}

// Everything about the outputs that can be checked is checked before the
// long work: the recipe, the paths and the picture's size (returned).
std::pair<int, int> check_outputs(const Args& a) {
  try {
    ops::parse_recipe(a.recipe);
  } catch (const InputError& e) {
    throw InputError(std::string("--ops: ") + e.what());
  }
  cli::check_output_path(a.output, "-o", io::kMeshExtensions, true);
  if (!a.picture.empty()) cli::check_output_path(a.picture, "--picture", {".png"}, true);
  if (!a.keep_volume.empty()) cli::check_output_path(a.keep_volume, "--keep-volume", {".hfv"}, true);
  cli::check_distinct_outputs({{"-o", a.output}, {"--picture", a.picture}, {"--keep-volume", a.keep_volume}});
  return cli::parse_image_size(a.picture_size, "--picture-size");
}

// The picture, rendered, and the outputs, written: the folders are made
// before any file is written, and the mesh, the volume and the picture
// appear together or not at all.
OutputTimings write_outputs(const pipeline::ReconstructResult& result, const Args& a, std::pair<int, int> picture_size,
                            const ProgressFn& progress) {
  OutputTimings out_timings;
  Stopwatch clock;
  std::optional<render::Image> picture;
  if (!a.picture.empty()) {
    if (progress) progress("picture", 0.0);
    render::RenderOptions ro;
    std::tie(ro.width, ro.height) = picture_size;
    ro.caption = fmt::format("{} fill={} ops={} genus={}", std::filesystem::path(a.conf).filename().string(), a.fill,
                             a.recipe, result.report.genus ? std::to_string(*result.report.genus) : "n/a");
    picture = render::render_mesh(result.mesh, ro);
    out_timings.picture_pixels = static_cast<std::uint64_t>(ro.width) * static_cast<std::uint64_t>(ro.height);
  }
  out_timings.picture_s = clock.lap();
  if (progress) progress("write", 0.0);
  create_parent(a.output, "-o");
  if (result.volume && !a.keep_volume.empty()) create_parent(a.keep_volume, "--keep-volume");
  if (picture) create_parent(a.picture, "--picture");
  OutputBatch outputs;
  // With --evaluate, a PLY carries each vertex's distance to the
  // nearest scan point as `quality`, which MeshLab colours by.
  io::write_mesh(result.mesh, a.output,
                 {.vertex_quality = io::mesh_format_of(a.output) == io::MeshFormat::kPly
                                        ? std::span<const float>(result.vertex_distance_m)
                                        : std::span<const float>()});
  if (result.volume && !a.keep_volume.empty()) volume::write_volume(*result.volume, a.keep_volume);
  if (picture) render::write_png(*picture, a.picture);
  outputs.commit();
  out_timings.write_s = clock.lap();
  std::error_code size_error;
  out_timings.written_bytes = std::filesystem::file_size(a.output, size_error);
  return out_timings;
}

// The text report of a run (without --json).
void print_summary(const pipeline::ReconstructResult& result, const Args& a, double voxel_m,
                   const OutputTimings& out_timings, const cli::BrickFigures* bricks) {
  const auto& t = result.timings;
  std::cout << fmt::format("{} scans, {} points; voxel {:.3g} mm, ramp {:.3g} voxels; ops {}; fill {}\n", result.scans,
                           result.scan_points, voxel_m * 1000, result.ramp_voxels, a.recipe, a.fill);
  std::cout << fmt::format("merged: {} EMPTY, {} UNSEEN, {} SEEN voxels\n", result.merged.empty, result.merged.unseen,
                           result.merged.seen);
  if (result.alignment) std::cout << cli::align_summary(*result.alignment) << "\n";
  std::cout << fmt::format(
      "time: load {:.2f} s, align {:.2f} s, merge {:.2f} s, stats {:.2f} s, ops {:.2f} s, fill {:.2f} s, "
      "handles {:.2f} s, "
      "extract {:.2f} s, caps {:.2f} s, fan {:.2f} s, report {:.2f} s; total {:.2f} s; picture {:.2f} s, write "
      "{:.2f} s; "
      "peak memory {:.0f} MB\n",
      t.load_s, t.align_s, t.merge_s, t.stats_s, t.ops_s, t.fill_s, t.handles_s, t.extract_s, t.caps_s, t.fan_s,
      t.report_s, t.total_s, out_timings.picture_s, out_timings.write_s, t.peak_rss_mb);
  if (result.handles)
    std::cout << cli::removal_summary(*result.handles) << "\n" << cli::applied_repairs(*result.handles);
  if (result.scan_to_mesh)
    std::cout << fmt::format("scan points to mesh: mean {:.3f} mm, p90 {:.3f} mm, p99 {:.3f} mm\n",
                             result.scan_to_mesh->mean_m * 1e3, result.scan_to_mesh->p90_m * 1e3,
                             result.scan_to_mesh->p99_m * 1e3);
  if (result.invented)
    std::cout << fmt::format("invented surface (> 2 mm from any scan point): {:.1f} % of {:.4f} m2\n",
                             result.invented->fraction * 100, result.invented->area_m2);
  std::cout << cli::report_table(result.report);
  if (bricks && !bricks->seconds.empty()) {
    double sum = 0, slowest = 0;
    for (double s : bricks->seconds) {
      sum += s;
      slowest = std::max(slowest, s);
    }
    std::string peaks;
    for (const auto& [worker, mb] : bricks->worker_peak_mb)
      peaks += fmt::format("{}{:.0f}", peaks.empty() ? "" : ", ", mb);
    std::cout << fmt::format(
        "bricks: {} on {} workers ({}), {:.2f} s of merging in all, the slowest {:.2f} s; peak "
        "memory per worker {} MB\n",
        bricks->seconds.size(), bricks->worker_peak_mb.size(),
        a.dask.scheduler.empty() ? "local cluster" : a.dask.scheduler, sum, slowest, peaks);
  }
  std::cout << "wrote " << a.output;
  if (!a.picture.empty()) std::cout << " and " << a.picture;
  std::cout << "\n";
}

// The pipeline with the merge in bricks on Dask, in a fresh folder below
// --work-dir (or the temporary folder) that is removed afterwards.
pipeline::ReconstructResult reconstruct_in_bricks(const Args& a, const pipeline::ReconstructOptions& opts,
                                                  cli::BrickFigures& figures) {
  if (!a.dask.scheduler.empty() && a.dask.workers)
    throw cli::UsageError("--workers: with --scheduler the workers are the scheduler's");
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path parent = a.work_dir.empty() ? fs::temp_directory_path(ec) : fs::path(a.work_dir);
  if (ec) throw IoError("--work-dir: no temporary folder: " + ec.message());
  fs::create_directories(parent, ec);
  if (ec) throw IoError(fmt::format("--work-dir: cannot create '{}': {}", parent.string(), ec.message()));
  std::string pattern = (fs::absolute(parent) / ".holefill-bricks-XXXXXX").string();
  if (!::mkdtemp(pattern.data()))
    throw IoError(fmt::format("--work-dir: cannot make a folder in '{}': {}", parent.string(), std::strerror(errno)));
  const fs::path folder = pattern;
  struct Remove {
    fs::path path;
    ~Remove() {
      std::error_code ignored;
      fs::remove_all(path, ignored);
    }
  } remove{folder};
  // On this machine the cores are shared among the local workers; a
  // scheduler's worker takes its machine's.
  const int threads = a.dask.scheduler.empty() ? std::max(1, cli::local_workers({}) / cli::local_workers(a.dask)) : 0;
  bricks::BrickedResult bricked =
      bricks::reconstruct_in_bricks(a.conf, opts,
                                    {.count = a.bricks,
                                     .threads_per_brick = threads,
                                     .work_dir = folder,
                                     .run = cli::dask_runner(a.dask, figures, opts.progress)});
  figures.plan_s = bricked.plan_s;
  figures.run_s = bricked.run_s;
  figures.assemble_s = bricked.assemble_s;
  return std::move(bricked.result);
}

const bool kRegistered = cli::register_command(
    {"reconstruct", "Range scans to a closed mesh: merge, operators, hole filling, extraction, topology report",
     [](CLI::App& app) -> cli::RunFn {
       auto args = std::make_shared<Args>();
       app.add_option("SCANS", args->conf, "the .conf of aligned range scans (default: the bundled bunny)");
       app.add_option("-o,--output", args->output,
                      "output mesh, .ply, .obj, .off or .stl (default with the bunny: out/bunny.ply)");
       app.add_option("--voxel", args->voxel, "voxel size: metres, or with mm/cm (default 0.5mm)");
       app.add_option("--ops", args->recipe, "operator recipe, e.g. dilate:1,erode:1 ('none' for no operators)")
           ->capture_default_str();
       app.add_option("--fill", args->fill, "hole filler: cut (default), vrip, fan, none")->capture_default_str();
       args->merge.add_to(app);
       app.add_option("--min-component-faces", args->min_component_faces,
                      "drop connected components with fewer faces (0 keeps all)")
           ->capture_default_str();
       app.add_option("--handle-loop", args->handle_loop,
                      "remove handles whose shorter loop is below this length (cut fill only)")
           ->capture_default_str();
       app.add_flag("--no-handle-removal", args->no_handle_removal, "keep every handle, speck and cavity");
       app.add_flag("--explain-handles", args->explain_handles,
                    "locate the handles the stage leaves and say why each stayed (forbidden voxels, loop too long, "
                    "target reached, no repair alone): one more search, about as long as the stage's first");
       app.add_option("--genus-target", args->genus_target,
                      "remove handles smallest first until the genus is N (whatever their size; N >= 0)");
       app.add_flag("--keep-components", args->keep_components, "keep every piece (no speck removal)");
       app.add_option("--handle-repair", args->handle_repair,
                      "how handles may be removed: both (each by the cheaper), fill, cut")
           ->capture_default_str();
       app.add_option(
              "--handle-method", args->handle_method,
              "how handle repairs are found: thinning (plugs and membranes), reeb (slice cross-sections "
              "on the cycles of a Reeb-graph sweep, Wood et al. 2004), both (their candidates together), mesh-loops "
              "(cross-sections spanned by short non-separating loops on the mesh, Guskov and Wood 2001) or all")
           ->capture_default_str();
       app.add_option("--caps", args->caps,
                      "shape of the caps the cut makes: smooth (each as its rim implies: planar where a creased, "
                      "planar rim says the object stood on something, else curved to continue the surface), curved "
                      "(every cap faired against the surface around it) or flat (the cut's lids)")
           ->capture_default_str();
       app.add_option("--cap-continuity", args->cap_continuity,
                      "smooth caps continue the surface's tangent plane (1) or its curvature too (2)")
           ->capture_default_str();
       app.add_option("--bounds", args->bounds,
                      "world box to merge, x0,y0,z0,x1,y1,z1 in metres (default: the scans' box plus a margin)");
       app.add_option("--picture", args->picture, "also render the mesh to this PNG");
       app.add_option("--picture-size", args->picture_size, "size of the picture, WxH pixels")->capture_default_str();
       app.add_option("--keep-volume", args->keep_volume, "also write the repaired volume (.hfv)");
       app.add_flag("--view", args->view,
                    "then serve the repaired volume (as --keep-volume writes it) in the browser viewer, until Ctrl-C");
       app.add_option("--view-port", args->view_port, "with --view: port on 127.0.0.1, 0 = a free one (default 0)");
       app.add_flag("--evaluate", args->evaluate,
                    "measure scan-point-to-mesh distances and invented area; a .ply output gets each vertex's distance "
                    "to the nearest scan point as its quality (MeshLab colours by it)");
       app.add_flag("--json", args->json, "print one JSON object instead of the table");
       app.add_flag(
           "--profile", args->profile,
           "also print each stage's seconds, share of the run and throughput (voxels, triangles... per second; "
           "on stderr with --json, whose \"profile\" holds the same)");
       app.add_option("--threads", args->threads, "worker threads (0 = all cores)")->capture_default_str();
       args->memory.add_to(app);
       app.add_option("--bricks", args->bricks,
                      "merge in N bricks, each a task on Dask distributed (docs/distributed.md); --max-memory then "
                      "bounds each brick's merge and the stages after it")
           ->check(CLI::Range(1, 100000));
       app.add_option("--scheduler", args->dask.scheduler,
                      "with --bricks: tcp://HOST:PORT of a running dask-scheduler (default: a local cluster of this "
                      "machine's cores)");
       app.add_option("--workers", args->dask.workers,
                      "with --bricks and no --scheduler: worker processes of the local cluster (default: one per core)")
           ->check(CLI::Range(1, 4096));
       app.add_option("--work-dir", args->work_dir,
                      "with --bricks: the folder for the plan and the bricks' volumes, seen at the same path by every "
                      "worker (default: the system's temporary folder); a fresh folder in it is removed at the end");
       return [args] {
         if (args->view) cli::require(cli::Feature::kViewer, "reconstruct --view");
         if (args->conf.empty()) {
           args->conf = bundled_bunny().string();
           if (args->output.empty()) args->output = "out/bunny.ply";
           if (args->picture.empty()) args->picture = "out/bunny.png";
         }
         if (args->output.empty()) throw InputError("reconstruct: -o/--output is required with SCANS");
         const double voxel_m = cli::parse_length_m(args->voxel, "--voxel");
         const pipeline::ReconstructOptions opts = options_from(*args, voxel_m);
         const std::pair<int, int> picture_size = check_outputs(*args);
         if (args->view) cli::take_stop_signals();  // before the pipeline starts worker threads
         if (args->bricks == 0 && (!args->dask.scheduler.empty() || args->dask.workers || !args->work_dir.empty()))
           throw cli::UsageError("--scheduler, --workers and --work-dir go with --bricks N");
         cli::BrickFigures bricks;
         const pipeline::ReconstructResult result =
             args->bricks ? reconstruct_in_bricks(*args, opts, bricks) : pipeline::reconstruct(args->conf, opts);
         const OutputTimings out_timings = write_outputs(result, *args, picture_size, opts.progress);
         if (args->json) {
           if (args->profile) std::cerr << cli::profile_table(stage_profile(result, out_timings));
           std::cout << result_json(result, *args, voxel_m, out_timings, args->bricks ? &bricks : nullptr).dump(2)
                     << "\n";
         } else {
           print_summary(result, *args, voxel_m, out_timings, args->bricks ? &bricks : nullptr);
           if (args->profile) std::cout << cli::profile_table(stage_profile(result, out_timings));
         }
         if (args->view) {
           std::cout.flush();
           return cli::serve_view(*result.volume, args->conf + " (repaired)",
                                  {.port = args->view_port, .threads = args->threads});
         }
         return 0;
       };
     }});

}  // namespace
}  // namespace holefill
