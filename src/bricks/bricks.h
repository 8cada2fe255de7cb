#pragma once
// holefill::bricks: a campaign (a .conf and a voxel size) merged in bricks
// that run apart, in other processes or on other machines, then made one
// volume again for the stages after the merge (docs/distributed.md).
//
// A plan fixes everything a brick needs so that it can run anywhere: the
// campaign's grid, the scans' refined poses (exactly as the alignment left
// them), the merge's options, and per brick its box and the scans that
// reach it. A brick's merge reads only those scans and gives, voxel for
// voxel, that box of the whole campaign's merge (merge::MergeOptions::region),
// so the assembled volume, and the mesh made from it, are what
// pipeline::reconstruct makes from the same options in one process.
//
// What runs in bricks today is the merge, the larger part of the memory at
// fine voxels and the part that grows with the scans. The operators, the
// cut, the handle stage, extraction and the caps then run in one process
// on the assembled volume (reconstruct_in_bricks).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "align/align.h"
#include "core/core.h"
#include "merge/merge.h"
#include "pipeline/pipeline.h"
#include "scan/scan.h"
#include "volume/volume.h"

namespace holefill::bricks {

struct Brick {
  Box box;                         // voxels of the campaign's grid, inclusive
  std::vector<std::size_t> scans;  // the scans that reach it (merge::scans_reaching), in .conf order
  std::uint64_t memory_bytes = 0;  // its merge's estimated peak, its scans included
};

struct Plan {
  std::filesystem::path conf;  // absolute
  // The merge's options, with `grid` set to the campaign's grid and
  // `threads` to each brick's share; no region, no progress.
  merge::MergeOptions merge;
  std::vector<scan::RigidTransform> poses;  // per scan of the .conf, as merged
  // The volume's evidence scalars (volume::Evidence), from the whole
  // campaign: the alignment's median residual and the scans' spacing.
  double scan_disagreement_m = 0, scan_spacing_m = 0;
  std::vector<Brick> bricks;
  // The peak memory each worker may use (--max-memory's share), bytes;
  // 0 = none. A brick whose estimate exceeds it is refused up front.
  std::uint64_t max_memory_bytes = 0;
};

// `count` boxes that tile `dims`: count = nx * ny * nz, the factors chosen
// for the least area of cuts between boxes, boundaries on multiples of 8
// voxels where the grid allows. InputError if count < 1 or the grid has
// fewer voxels along an axis than the boxes it needs there.
std::vector<Box> split_grid(Dims dims, int count);

// A planned campaign, with what planning it measured.
struct Campaign {
  Plan plan;
  std::optional<align::AlignResult> alignment;  // if opts.align
  std::size_t scans = 0, scan_points = 0;
  double load_s = 0, align_s = 0;
  // With opts.evaluate, the scans at their refined poses, points only
  // (their meshes are the bricks' to make): the evaluation measures the
  // mesh against them. Empty otherwise.
  std::vector<scan::AlignedScan> evaluation_scans;
};

// Loads the scans of `conf`, aligns them (as opts asks), and plans `count`
// bricks of the grid reconstruct would merge, each brick's merge to run
// with `threads_per_brick` threads (0 = all cores). opts.max_memory_bytes
// is each worker's bound: ResourceError naming the brick whose merge's
// estimate exceeds it, and naming the stages after the merge when their
// estimate (pipeline::estimate_memory_bytes over the whole grid) does.
// InputError as reconstruct for bad input or options.
Campaign plan_campaign(const std::filesystem::path& conf, const pipeline::ReconstructOptions& opts, int count,
                       int threads_per_brick = 0);

// The plan as JSON, every number exact (doubles round-trip, floats are
// doubles), written atomically; read_plan throws InputError naming the
// file and the field at fault.
void write_plan(const Plan& plan, const std::filesystem::path& path);
Plan read_plan(const std::filesystem::path& path);

struct BrickResult {
  double seconds = 0;         // load and merge
  volume::VolumeStats stats;  // of the brick's volume
  std::size_t scans = 0;      // scans it read
};

// Merges brick `index` of the plan from its scans alone and writes it, with
// its weak-evidence mask as evidence, to `output` (.hfv) atomically: a
// brick run twice writes the same bytes. InputError naming the brick and
// the scan (its .conf line and file) at fault for a scan that cannot be
// read; ResourceError naming the brick when its estimate exceeds
// plan.max_memory_bytes.
BrickResult merge_brick(const Plan& plan, std::size_t index, const std::filesystem::path& output);

// The campaign's merged volume, with its evidence, from the bricks' files
// (bricks[i] for plan.bricks[i]). InputError naming the file for a brick
// whose grid is not the plan's box.
volume::Volume assemble(const Plan& plan, std::span<const std::filesystem::path> bricks);

// Runs the plan's bricks: given the plan's file and the file each brick is
// to write (in the plan's order), returns once every one of them exists or
// throws (holefill's errors pass through as they are).
using RunBricks =
    std::function<void(const std::filesystem::path& plan, std::span<const std::filesystem::path> outputs)>;

struct BrickOptions {
  int count = 1;
  int threads_per_brick = 0;
  std::filesystem::path work_dir;  // the plan and the bricks' files go here; must exist
  RunBricks run;
};

// reconstruct's result, and the seconds of the merge's three parts: the
// plan (after loading and aligning), running the bricks (the bricks are
// pasted as they arrive, meanwhile), and assembling what was left.
struct BrickedResult {
  pipeline::ReconstructResult result;
  double plan_s = 0, run_s = 0, assemble_s = 0;
};

// reconstruct in bricks: plan_campaign, write the plan into work_dir, run
// the bricks (`run`, which must create each output by renaming it into
// place whole: a thread of this call pastes each brick as its file
// appears; outputs of an earlier run are removed first), assemble, then
// the stages after the merge as
// pipeline::reconstruct_volume runs them. The result is reconstruct's for
// the same options (the mesh, the report, the figures), with merge_s the
// wall time of the plan, the bricks and their assembly. The bricks' files
// stay in work_dir.
BrickedResult reconstruct_in_bricks(const std::filesystem::path& conf, const pipeline::ReconstructOptions& opts,
                                    const BrickOptions& bricks);

}  // namespace holefill::bricks
