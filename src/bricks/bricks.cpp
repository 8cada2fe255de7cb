#include "bricks/bricks.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <string>
#include <thread>
#include <utility>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <nlohmann/json.hpp>

#include "core/parallel.h"
#include "core/stopwatch.h"
#include "ops/ops.h"

namespace holefill::bricks {
namespace {

// What one scan holds in memory once read and triangulated: the points,
// the grid's indices, and the mesh's positions, normals, confidence and
// triangles (two per point at most).
std::uint64_t scan_bytes(const scan::AlignedScan& s) {
  const std::uint64_t points = s.scan.points.size(), cells = s.scan.grid.size();
  return points * (12 + 4) + cells * 4 + s.mesh.mesh.positions.size() * (12 + 12 + 4) +
         s.mesh.mesh.triangles.size() * 12;
}

std::string box_words(const Box& b) {
  return fmt::format("x {}..{}, y {}..{}, z {}..{}", b.x0, b.x1, b.y0, b.y1, b.z0, b.z1);
}

std::string brick_words(const Plan& plan, std::size_t index) {
  return fmt::format("brick {} of {} ({})", index + 1, plan.bricks.size(), box_words(plan.bricks[index].box));
}

// [begin, end) of part `i` of `n` along an axis of `size` voxels, on
// multiples of 8 where every part keeps at least 8 voxels.
std::pair<int, int> part_range(int size, int n, int i) {
  auto edge = [&](int k) {
    const auto exact = static_cast<int>(std::int64_t{size} * k / n);
    if (k == 0 || k == n || size / n < 16) return exact;
    return std::clamp((exact + 4) / 8 * 8, 1, size - 1);
  };
  return {edge(i), edge(i + 1)};
}

}  // namespace

std::vector<Box> split_grid(Dims dims, int count) {
  if (count < 1) throw InputError(fmt::format("bricks: count {} < 1", count));
  const std::array<std::int64_t, 3> d{dims.x, dims.y, dims.z};
  std::array<int, 3> best{0, 0, 0};
  std::int64_t best_cut = -1;
  for (int nx = 1; nx <= count; ++nx) {
    if (count % nx) continue;
    for (int ny = 1; ny <= count / nx; ++ny) {
      if ((count / nx) % ny) continue;
      const int nz = count / nx / ny;
      if (nx > d[0] || ny > d[1] || nz > d[2]) continue;
      const std::int64_t cut = (nx - 1) * d[1] * d[2] + (ny - 1) * d[0] * d[2] + (nz - 1) * d[0] * d[1];
      if (best_cut < 0 || cut < best_cut) {
        best_cut = cut;
        best = {nx, ny, nz};
      }
    }
  }
  if (best_cut < 0)
    throw InputError(fmt::format("bricks: {} bricks do not fit a {} x {} x {} grid", count, dims.x, dims.y, dims.z));
  std::vector<Box> boxes;
  for (int k = 0; k < best[2]; ++k)
    for (int j = 0; j < best[1]; ++j)
      for (int i = 0; i < best[0]; ++i) {
        const auto [x0, x1] = part_range(dims.x, best[0], i);
        const auto [y0, y1] = part_range(dims.y, best[1], j);
        const auto [z0, z1] = part_range(dims.z, best[2], k);
        boxes.push_back({x0, x1 - 1, y0, y1 - 1, z0, z1 - 1});
      }
  return boxes;
}

Campaign plan_campaign(const std::filesystem::path& conf, const pipeline::ReconstructOptions& opts, int count,
                       int threads_per_brick) {
  if (threads_per_brick < 0) throw InputError(fmt::format("bricks: threads per brick {} < 0", threads_per_brick));
  pipeline::validate(opts);
  Campaign c;
  Stopwatch clock;
  tbb::task_arena arena(arena_threads(opts.threads));
  std::vector<scan::AlignedScan> scans;
  arena.execute([&] { scans = scan::load_scans(conf, {}, opts.progress); });
  c.load_s = clock.lap();
  c.alignment = pipeline::align_poses(scans, pipeline::align_options_for(opts));
  c.align_s = clock.lap();

  Plan& plan = c.plan;
  std::uint64_t seen_voxels = 0;  // estimated, over all bricks
  plan.conf = std::filesystem::absolute(conf);
  plan.merge = pipeline::merge_options_for(opts);
  plan.merge.threads = threads_per_brick;
  plan.merge.grid = merge::merge_grid(scans, plan.merge);
  plan.max_memory_bytes = opts.max_memory_bytes;
  for (const scan::AlignedScan& s : scans) {
    plan.poses.push_back(s.to_world);
    c.scan_points += s.scan.points.size();
  }
  c.scans = scans.size();
  plan.scan_spacing_m = pipeline::median_grid_spacing_m(scans);
  plan.scan_disagreement_m = c.alignment ? c.alignment->after.median_m : 0.0;

  const std::vector<Box> boxes = split_grid(plan.merge.grid->dims, count);
  const std::vector<merge::RegionPlan> regions = merge::plan_regions(scans, plan.merge, boxes, true);
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    std::uint64_t bytes = pipeline::kBaseMemoryBytes + regions[b].estimate.bytes;
    for (std::size_t s : regions[b].scans) bytes += scan_bytes(scans[s]);
    plan.bricks.push_back({.box = boxes[b], .scans = regions[b].scans, .memory_bytes = bytes});
    seen_voxels += regions[b].estimate.seen_voxels;
  }
  for (std::size_t b = 0; b < plan.bricks.size(); ++b)
    check_memory(plan.bricks[b].memory_bytes, opts.max_memory_bytes, brick_words(plan, b),
                 fmt::format("its merge and its {} scans; use more bricks", plan.bricks[b].scans.size()));
  const Dims d = plan.merge.grid->dims;
  // The assembled volume, with its evidence, and the stages on it.
  check_memory(merge::volume_bytes(d, seen_voxels, true) + pipeline::estimate_memory_bytes(d, seen_voxels),
               opts.max_memory_bytes, "the stages after the merge (one process, on the assembled volume)",
               fmt::format("a {} x {} x {} grid, about {} SEEN voxels", d.x, d.y, d.z, seen_voxels));
  if (opts.evaluate) {
    for (scan::AlignedScan& s : scans) s.mesh = {};
    c.evaluation_scans = std::move(scans);
  }
  return c;
}

// ---- the plan as JSON

void write_plan(const Plan& plan, const std::filesystem::path& path) {
  using nlohmann::json;
  const merge::MergeOptions& m = plan.merge;
  json j;
  j["format"] = "holefill brick plan 1";
  j["conf"] = plan.conf.string();
  j["merge"] = {{"voxel_size_m", m.voxel_size_m},
                {"ramp_voxels", m.ramp_voxels},
                {"taper_back", m.taper_back},
                {"deep_back_voxels", m.deep_back_voxels},
                {"carve", m.carve},
                {"carve_margin_voxels", m.carve_margin_voxels},
                {"margin_voxels", m.margin_voxels},
                {"weak_carve_voxels", m.weak_carve_voxels},
                {"disagreement_ratio", m.disagreement_ratio},
                {"skip_far_runs", m.skip_far_runs},
                {"threads", m.threads},
                {"dims", {m.grid->dims.x, m.grid->dims.y, m.grid->dims.z}},
                {"origin_m", m.grid->origin_m}};
  json poses = json::array();
  for (const scan::RigidTransform& p : plan.poses) poses.push_back({{"t", {p.t.x, p.t.y, p.t.z}}, {"q", p.q}});
  j["poses"] = poses;
  j["scan_disagreement_m"] = plan.scan_disagreement_m;
  j["scan_spacing_m"] = plan.scan_spacing_m;
  j["max_memory_bytes"] = plan.max_memory_bytes;
  json bricks = json::array();
  for (const Brick& b : plan.bricks)
    bricks.push_back({{"box", {b.box.x0, b.box.x1, b.box.y0, b.box.y1, b.box.z0, b.box.z1}},
                      {"scans", b.scans},
                      {"memory_bytes", b.memory_bytes}});
  j["bricks"] = bricks;
  write_file_atomically(path, [&](std::ostream& out) { out << j.dump(1) << "\n"; });
}

namespace {

// The value at `field` (a '/'-separated path) of the plan's JSON, as T;
// InputError naming the file and the field otherwise.
template <typename T>
T field(const nlohmann::json& root, const std::string& pointer, const std::filesystem::path& path) {
  try {
    return root.at(nlohmann::json::json_pointer("/" + pointer)).get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: field {}: {}", path.string(), pointer, e.what()));
  }
}

}  // namespace

Plan read_plan(const std::filesystem::path& path) {
  const std::vector<char> text = read_file_bytes(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(fmt::format("{}: byte {}: not JSON ({})", path.string(), e.byte, e.what()));
  }
  if (!j.is_object() || j.value("format", "") != "holefill brick plan 1")
    throw InputError(path.string() + ": not a holefill brick plan (no \"format\": \"holefill brick plan 1\")");
  Plan plan;
  plan.conf = field<std::string>(j, "conf", path);
  merge::MergeOptions& m = plan.merge;
  m.voxel_size_m = field<double>(j, "merge/voxel_size_m", path);
  m.ramp_voxels = field<float>(j, "merge/ramp_voxels", path);
  m.taper_back = field<bool>(j, "merge/taper_back", path);
  m.deep_back_voxels = field<float>(j, "merge/deep_back_voxels", path);
  m.carve = field<bool>(j, "merge/carve", path);
  m.carve_margin_voxels = field<float>(j, "merge/carve_margin_voxels", path);
  m.margin_voxels = field<float>(j, "merge/margin_voxels", path);
  m.weak_carve_voxels = field<float>(j, "merge/weak_carve_voxels", path);
  m.disagreement_ratio = field<float>(j, "merge/disagreement_ratio", path);
  m.skip_far_runs = field<bool>(j, "merge/skip_far_runs", path);
  m.threads = field<int>(j, "merge/threads", path);
  const auto dims = field<std::array<int, 3>>(j, "merge/dims", path);
  m.grid = merge::MergeGrid{{dims[0], dims[1], dims[2]}, field<std::array<double, 3>>(j, "merge/origin_m", path)};
  if (const std::string problem = volume::grid_problem(m.grid->dims, m.voxel_size_m, m.grid->origin_m);
      !problem.empty())
    throw InputError(fmt::format("{}: field merge: {}", path.string(), problem));
  const std::size_t poses = field<nlohmann::json::array_t>(j, "poses", path).size();
  for (std::size_t i = 0; i < poses; ++i) {
    const auto t = field<std::array<float, 3>>(j, fmt::format("poses/{}/t", i), path);
    plan.poses.push_back({{t[0], t[1], t[2]}, field<std::array<float, 4>>(j, fmt::format("poses/{}/q", i), path)});
  }
  plan.scan_disagreement_m = field<double>(j, "scan_disagreement_m", path);
  plan.scan_spacing_m = field<double>(j, "scan_spacing_m", path);
  plan.max_memory_bytes = field<std::uint64_t>(j, "max_memory_bytes", path);
  const std::size_t bricks = field<nlohmann::json::array_t>(j, "bricks", path).size();
  for (std::size_t b = 0; b < bricks; ++b) {
    const auto box = field<std::array<int, 6>>(j, fmt::format("bricks/{}/box", b), path);
    Brick brick{.box = {box[0], box[1], box[2], box[3], box[4], box[5]},
                .scans = field<std::vector<std::size_t>>(j, fmt::format("bricks/{}/scans", b), path),
                .memory_bytes = field<std::uint64_t>(j, fmt::format("bricks/{}/memory_bytes", b), path)};
    if (brick.box.is_empty() || intersect(brick.box, Box::of(m.grid->dims)) != brick.box)
      throw InputError(
          fmt::format("{}: field bricks/{}/box: {} is not inside the grid", path.string(), b, box_words(brick.box)));
    for (std::size_t s : brick.scans)
      if (s >= plan.poses.size())
        throw InputError(fmt::format("{}: field bricks/{}/scans: scan {} past the {} poses", path.string(), b, s,
                                     plan.poses.size()));
    plan.bricks.push_back(std::move(brick));
  }
  return plan;
}

// ---- one brick

namespace {

// Scans `which` of the plan's .conf (indices into it), triangulated, at
// the plan's poses, read on `threads` threads; a scan that cannot be read
// is named with `who`, its .conf line and file (the first such scan in
// .conf order).
std::vector<scan::AlignedScan> read_scans(const Plan& plan, std::span<const std::size_t> which, int threads,
                                          const std::string& who) {
  const std::vector<scan::ConfEntry> entries = scan::read_conf(plan.conf);
  if (entries.size() != plan.poses.size())
    throw InputError(fmt::format("{}: {} lists {} scans, the plan has {} poses", who, plan.conf.string(),
                                 entries.size(), plan.poses.size()));
  const std::string conf_name = plan.conf.filename().string();
  std::vector<scan::AlignedScan> scans(which.size());
  tbb::task_arena arena(arena_threads(threads));
  std::vector<std::exception_ptr> failures(scans.size());
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, scans.size(), [&](std::size_t i) {
      const scan::ConfEntry& entry = entries[which[i]];
      try {
        scans[i].scan = scan::read_range_scan(entry.file);
        scans[i].to_world = plan.poses[which[i]];
        scans[i].mesh = scan::triangulate(scans[i].scan);
      } catch (...) {
        failures[i] = std::current_exception();
      }
    });
  });
  for (std::size_t i = 0; i < scans.size(); ++i) {
    if (!failures[i]) continue;
    const scan::ConfEntry& entry = entries[which[i]];
    const std::string where =
        fmt::format("{}: scan {}:{} ({}): ", who, conf_name, entry.line, entry.file.filename().string());
    try {
      std::rethrow_exception(failures[i]);
    } catch (const InputError& e) {
      throw InputError(where + e.what());
    } catch (const IoError& e) {
      throw IoError(where + e.what());
    }
  }
  return scans;
}

}  // namespace

BrickResult merge_brick(const Plan& plan, std::size_t index, const std::filesystem::path& output) {
  if (index >= plan.bricks.size())
    throw InputError(fmt::format("bricks: brick {} of a plan of {}", index + 1, plan.bricks.size()));
  const Brick& brick = plan.bricks[index];
  const std::string brick_name = brick_words(plan, index);
  check_memory(brick.memory_bytes, plan.max_memory_bytes, brick_name, "its merge and its scans; use more bricks");
  Stopwatch clock;
  std::vector<scan::AlignedScan> scans = read_scans(plan, brick.scans, plan.merge.threads, brick_name);
  merge::MergeOptions opts = plan.merge;
  opts.region = brick.box;
  // Once the depth images are rendered the scans are read no more: freed
  // there, the brick's peak holds the images without the scans.
  opts.images_rendered = [&] {
    for (scan::AlignedScan& s : scans) {
      s.mesh = {};
      s.scan = {};
    }
  };
  merge::MergeResult merged = merge::merge_scans_with_evidence(scans, opts);
  merged.volume.set_evidence({.weak = std::move(merged.weak_evidence)});
  volume::write_volume(merged.volume, output);
  return {.seconds = clock.lap(), .stats = volume::volume_stats(merged.volume), .scans = scans.size()};
}

namespace {

// The campaign's volume, brick by brick, in any order.
class Assembly {
 public:
  Assembly(const Plan& plan, int threads)
      : plan_(plan),
        arena_(arena_threads(threads)),
        volume_(plan.merge.grid->dims, plan.merge.voxel_size_m, plan.merge.grid->origin_m, volume::Element::unseen()),
        weak_(plan.merge.grid->dims, plan.merge.voxel_size_m, plan.merge.grid->origin_m, volume::Element::empty()),
        added_(plan.bricks.size(), false) {}

  bool has(std::size_t b) const { return added_[b]; }

  // Pastes brick b's file; InputError naming it if its grid is not the
  // plan's box.
  void add(std::size_t b, const std::filesystem::path& file) {
    paste(b, file);
    trim();
  }

  // The volume with its evidence, once every brick is in.
  volume::Volume finish() {
    volume_.set_evidence({.weak = std::move(weak_),
                          .scan_disagreement_m = plan_.scan_disagreement_m,
                          .scan_spacing_m = plan_.scan_spacing_m});
    return std::move(volume_);
  }

 private:
  // The brick's file, read whole and freed once pasted: its pages go back
  // to the system, so that they do not stay in the process's peak beside
  // what the stages allocate later (on other threads' heaps).
  static void trim() {
#if defined(__GLIBC__)
    malloc_trim(0);
#endif
  }

  void paste(std::size_t b, const std::filesystem::path& file) {
    const Box& box = plan_.bricks[b].box;
    const volume::Volume part = volume::read_volume(file);
    const Dims d = part.dims();
    if (d != Dims{box.x1 - box.x0 + 1, box.y1 - box.y0 + 1, box.z1 - box.z0 + 1} ||
        part.voxel_size_m() != plan_.merge.voxel_size_m)
      throw InputError(fmt::format("{}: a {} x {} x {} grid of {} m voxels, not {}'s box", file.string(), d.x, d.y, d.z,
                                   part.voxel_size_m(), brick_words(plan_, b)));
    // Planes in parallel: the lines are allocated on the pool's threads, as
    // a merge allocates them, so the stages after it reuse their memory.
    arena_.execute([&] {
      tbb::parallel_for(0, d.z, [&](int z) {
        volume::paste(volume_, part, {box.x0, box.y0, box.z0}, z, z);
        if (part.evidence().weak) volume::paste(weak_, *part.evidence().weak, {box.x0, box.y0, box.z0}, z, z);
      });
    });
    added_[b] = true;
  }

  const Plan& plan_;
  tbb::task_arena arena_;
  volume::Volume volume_, weak_;
  std::vector<bool> added_;
};

}  // namespace

volume::Volume assemble(const Plan& plan, std::span<const std::filesystem::path> bricks) {
  if (bricks.size() != plan.bricks.size())
    throw InputError(fmt::format("bricks: {} files for a plan of {} bricks", bricks.size(), plan.bricks.size()));
  Assembly assembly(plan, 0);
  for (std::size_t b = 0; b < bricks.size(); ++b) assembly.add(b, bricks[b]);
  return assembly.finish();
}

BrickedResult reconstruct_in_bricks(const std::filesystem::path& conf, const pipeline::ReconstructOptions& opts,
                                    const BrickOptions& bricks) {
  if (!bricks.run) throw InputError("reconstruct: bricks: no way to run them (run)");
  ops::parse_recipe(opts.recipe);  // fail on a bad recipe before the long work
  BrickedResult out;
  Stopwatch total, clock;
  Campaign campaign = plan_campaign(conf, opts, bricks.count, bricks.threads_per_brick);
  const std::filesystem::path plan_path = bricks.work_dir / "plan.json";
  write_plan(campaign.plan, plan_path);
  std::vector<std::filesystem::path> outputs;
  for (std::size_t b = 0; b < campaign.plan.bricks.size(); ++b)
    outputs.push_back(bricks.work_dir / fmt::format("brick-{:04}.hfv", b + 1));
  for (const std::filesystem::path& f : outputs) {
    std::error_code ignored;
    std::filesystem::remove(f, ignored);  // none of an earlier run is pasted
  }
  out.plan_s = clock.lap() - campaign.load_s - campaign.align_s;
  // The bricks are pasted as their files appear (each is renamed into
  // place whole), while the others still run.
  Assembly assembly(campaign.plan, opts.threads);
  std::atomic<bool> bricks_done{false};
  std::exception_ptr paste_error;
  std::thread paster([&] {
    try {
      while (true) {
        const bool last_round = bricks_done.load();
        for (std::size_t b = 0; b < outputs.size(); ++b) {
          std::error_code ec;
          if (!assembly.has(b) && std::filesystem::exists(outputs[b], ec)) assembly.add(b, outputs[b]);
        }
        if (last_round) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    } catch (...) {
      paste_error = std::current_exception();
    }
  });
  try {
    bricks.run(plan_path, outputs);
  } catch (...) {
    bricks_done = true;
    paster.join();
    throw;
  }
  out.run_s = clock.lap();
  bricks_done = true;
  paster.join();
  if (paste_error) std::rethrow_exception(paste_error);
  for (std::size_t b = 0; b < outputs.size(); ++b)
    if (!assembly.has(b))
      throw InputError(fmt::format("bricks: {} was not written by the bricks' run", outputs[b].string()));
  volume::Volume merged = assembly.finish();
  out.assemble_s = clock.lap();
  const volume::VolumeStats merged_stats = volume::volume_stats(merged);
  const double stats_s = clock.lap();

  pipeline::ReconstructResult& r = out.result;
  r = pipeline::reconstruct_volume(std::move(merged), opts);
  r.timings.load_s = campaign.load_s;
  r.timings.align_s = campaign.align_s;
  r.timings.merge_s = out.plan_s + out.run_s + out.assemble_s;
  r.timings.stats_s = stats_s;
  r.timings.total_s = total.lap();
  r.timings.peak_rss_mb = pipeline::peak_rss_mb();
  r.alignment = std::move(campaign.alignment);
  r.merged = merged_stats;
  r.scans = campaign.scans;
  r.scan_points = campaign.scan_points;
  r.ramp_voxels = campaign.plan.merge.ramp_voxels;
  if (opts.evaluate) pipeline::evaluate(r, campaign.evaluation_scans, opts);
  return out;
}

}  // namespace holefill::bricks
