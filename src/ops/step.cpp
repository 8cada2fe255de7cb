// One step of a recipe applied to a volume, and recipes as steps (ops.h).
#include <string>
#include <utility>

#include "ops/ops.h"

namespace holefill::ops {

const OperatorInfo* find_operator(std::string_view name) {
  for (const OperatorInfo& row : kOperatorTable)
    if (row.name == name) return &row;
  return nullptr;
}

std::string operator_names() {
  std::string names;
  for (const OperatorInfo& row : kOperatorTable) {
    if (!names.empty()) names += ", ";
    names += row.name;
  }
  return names;
}

namespace {

// InputError for a count outside [1, the row's max_count].
void check_count(const Step& step) {
  const OperatorInfo& info = operator_info(step.op);
  if (step.sweeps < 1 || step.sweeps > info.max_count)
    throw InputError(std::string(info.name) + ": " + (info.kind == OperatorKind::kDiffusion ? "reach " : "sweeps ") +
                     std::to_string(step.sweeps) + " not in [1, " + std::to_string(info.max_count) + "]");
}

}  // namespace

StepResult apply_step(volume::Volume& volume, const Step& step, const SweepOptions& opts) {
  check_count(step);
  const OperatorInfo& info = operator_info(step.op);
  StepResult result;
  if (info.kind == OperatorKind::kDiffusion) {
    DiffuseOptions diffuse_opts = diffuse_options(step, opts.box);
    diffuse_opts.keep_undo = opts.keep_undo;
    diffuse_opts.progress = opts.progress;
    DiffuseResult solved = diffuse(volume, diffuse_opts);
    result.voxels_changed = solved.voxels_changed;
    result.undo = std::move(solved.undo);
    solved.undo = {};
    result.solve = std::move(solved);
    return result;
  }
  // The replaced lines are kept when asked for, and whenever a progress
  // callback might cancel the step, so that it can be undone.
  SweepOptions one = opts;
  one.keep_undo = opts.keep_undo || static_cast<bool>(opts.progress);
  one.progress = {};
  try {
    for (int i = 0; i < step.sweeps; ++i) {
      SweepResult r = sweep(volume, step.op, one);
      result.voxels_changed += r.voxels_changed;
      for (UndoRecord::Line& line : r.undo.lines) result.undo.lines.push_back(std::move(line));
      if (opts.progress) opts.progress(info.name, static_cast<double>(i + 1) / step.sweeps);
    }
  } catch (...) {
    undo(volume, std::move(result.undo));
    throw;
  }
  if (!opts.keep_undo) result.undo = {};
  return result;
}

std::int64_t apply_recipe(volume::Volume& volume, std::span<const Step> steps, const SweepOptions& opts) {
  for (const Step& step : steps) check_count(step);  // every step before the first is applied
  // Progress after each sweep and each solve, as one fraction of the recipe.
  int total = 0;
  for (const Step& step : steps) total += is_diffusion(step.op) ? 1 : step.sweeps;
  SweepOptions one = opts;
  one.keep_undo = false;
  one.progress = {};
  std::int64_t changed = 0;
  int done = 0;
  for (const Step& step : steps) {
    const int parts = is_diffusion(step.op) ? 1 : step.sweeps;
    const Step part = is_diffusion(step.op) ? step : Step{step.op, 1};
    for (int i = 0; i < parts; ++i) {
      changed += apply_step(volume, part, one).voxels_changed;
      ++done;
      if (opts.progress) opts.progress(operator_name(step.op), static_cast<double>(done) / total);
    }
  }
  return changed;
}

}  // namespace holefill::ops
