#pragma once
// holefill::ops: the thesis operators on the UNSEEN-EMPTY boundary
// (Firestone, sections 3.3-3.5) and the whole-model morphology of Nooruddin
// & Turk, each a double-buffered sweep that may be limited to a box.
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/core.h"
#include "volume/volume.h"

namespace holefill::ops {

enum class Operator {
  kErode,          // UNSEEN with an EMPTY 6-neighbour becomes EMPTY
  kDilate,         // EMPTY with an UNSEEN 6-neighbour becomes UNSEEN
  kExpand,         // normal-guided isosurface expansion (26-neighbourhood)
  kErodeAll,       // SEEN or UNSEEN with an EMPTY 6-neighbour becomes EMPTY
  kDilateAll,      // EMPTY with a SEEN or UNSEEN 6-neighbour becomes UNSEEN
  kDiffuse,        // volumetric diffusion of the distance (diffuse(); not a sweep)
  kDiffuseNormal,  // the same, guided by the SEEN normals (DiffuseOptions::normal_guided)
};

// The operator table: every operator's name, kind, limit, rule and help.
// The recipe parser, the sweeps, the commands' help and errors, the
// viewer's buttons (GET /api/operators) and the Python docstring all read
// it. A new 6-neighbour morphology is an Operator and a row here, nothing
// else; a new kind of sweep is a kernel beside expand's in sweep.cpp.
enum class OperatorKind {
  kMorphology,  // sweeps of the row's MorphRule (sweep()); the count is the number of sweeps
  kExpand,      // sweeps of the normal-guided expansion (sweep()); the count is the number of sweeps
  kDiffusion,   // one solve (diffuse()); the count is its reach in voxels
};

// A 6-neighbour rule: a voxel whose state is one of `from` and that has a
// 6-neighbour whose state is one of `trigger` becomes `to` (EMPTY: empty();
// UNSEEN: unseen()). A set of one state repeats it.
struct MorphRule {
  volume::State from[2];
  volume::State trigger[2];
  volume::State to;
};

// The most sweeps of a step: more move a boundary farther than any volume
// is wide.
inline constexpr int kMaxSweeps = 1 << 16;
// The most reach of a diffusion step, voxels.
inline constexpr int kMaxDiffuseReach = 64;

struct OperatorInfo {
  Operator op;
  std::string_view name;  // the recipe name
  OperatorKind kind;
  int max_count;          // the most sweeps, or a diffusion's most reach
  std::string_view help;  // one sentence: what changes
  MorphRule rule{};       // kMorphology only
};

namespace table {
using enum volume::State;
inline constexpr OperatorInfo kRows[] = {
    {Operator::kErode,
     "erode",
     OperatorKind::kMorphology,
     kMaxSweeps,
     "an UNSEEN voxel with an EMPTY face neighbour becomes EMPTY (removes floating noise, opens pinholes)",
     {{kUnseen, kUnseen}, {kEmpty, kEmpty}, kEmpty}},
    {Operator::kDilate,
     "dilate",
     OperatorKind::kMorphology,
     kMaxSweeps,
     "an EMPTY voxel with an UNSEEN face neighbour becomes UNSEEN (closes pinholes and tunnels)",
     {{kEmpty, kEmpty}, {kUnseen, kUnseen}, kUnseen}},
    {Operator::kExpand, "expand", OperatorKind::kExpand, kMaxSweeps,
     "a SEEN voxel's element is copied to its neighbours nearly perpendicular to its normal (isosurface "
     "expansion into holes)"},
    {Operator::kErodeAll,
     "erode-all",
     OperatorKind::kMorphology,
     kMaxSweeps,
     "a SEEN or UNSEEN voxel with an EMPTY face neighbour becomes EMPTY",
     {{kUnseen, kSeen}, {kEmpty, kEmpty}, kEmpty}},
    {Operator::kDilateAll,
     "dilate-all",
     OperatorKind::kMorphology,
     kMaxSweeps,
     "an EMPTY voxel with a SEEN or UNSEEN face neighbour becomes UNSEEN",
     {{kEmpty, kEmpty}, {kUnseen, kSeen}, kUnseen}},
    {Operator::kDiffuse, "diffuse", OperatorKind::kDiffusion, kMaxDiffuseReach,
     "volumetric diffusion (Davis et al.) grows the signed distance into UNSEEN voxels up to its reach from the "
     "surface"},
    {Operator::kDiffuseNormal, "diffuse-normal", OperatorKind::kDiffusion, kMaxDiffuseReach,
     "diffusion guided by the SEEN normals (along the surface, held back across it)"},
};
}  // namespace table
inline constexpr std::span<const OperatorInfo> kOperatorTable{table::kRows};

// The table's row of `op`.
constexpr const OperatorInfo& operator_info(Operator op) {
  for (const OperatorInfo& row : kOperatorTable)
    if (row.op == op) return row;
  return kOperatorTable[0];  // unreachable: every Operator has a row (ops_test checks)
}
// The row named `name`, or nullptr.
const OperatorInfo* find_operator(std::string_view name);
// "erode, dilate, ...": the names in table order, for help and errors.
std::string operator_names();

// Whether the operator is a diffusion (a solve by diffuse(), not a sweep).
constexpr bool is_diffusion(Operator op) { return operator_info(op).kind == OperatorKind::kDiffusion; }

// One step of a recipe: an operator and how many sweeps of it (for
// diffuse and diffuse-normal: its reach in voxels, DiffuseOptions::reach).
struct Step {
  Operator op = Operator::kErode;
  int sweeps = 1;  // >= 1
  friend bool operator==(const Step&, const Step&) = default;
};
// Parses "erode:2,dilate:2,expand:1" (the names of kOperatorTable; ":N"
// optional, default 1, at most the row's max_count); "" or "none" is the
// empty recipe. InputError naming the token otherwise.
std::vector<Step> parse_recipe(std::string_view text);
std::string format_recipe(std::span<const Step> steps);

// The recipe name of an operator (its row of kOperatorTable).
constexpr std::string_view operator_name(Operator op) { return operator_info(op).name; }

struct SweepOptions {
  std::optional<Box> box = {};         // only voxels in the box may change; none = whole volume
  float expand_tolerance_deg = 22.5f;  // expand: max |angle - 90 deg|, in (0, 90]
  int threads = 0;                     // 0 = all cores; results do not depend on it
  ProgressFn progress = {};            // optional, stage = operator name
  bool keep_undo = false;              // sweep(): return the replaced lines in SweepResult::undo
};

// The encoded lines a sweep replaced, in the order it replaced them: enough
// to undo it with undo(). Costs what the old lines cost (a few bytes per
// constant run, up to 8 per SEEN voxel), nothing for lines left unchanged.
struct UndoRecord {
  struct Line {
    int y = 0, z = 0;                // the scanline
    volume::EncodedLine old_line{};  // its content before the sweep
  };
  std::vector<Line> lines{};
  std::size_t memory_bytes() const;
};

// What one sweep did. Counters are for tests and benchmarks: a line is
// "visited" when it lies in the box, "skipped" when its run headers and its
// neighbours' showed it cannot change (nothing decoded), "decoded" counts
// every decode of a line into the scanline cache (at most three reads per
// line and sweep, plus one for the write copy of a line that changes),
// "encoded" every line re-encoded (only lines with a changed voxel).
struct SweepResult {
  std::int64_t voxels_changed = 0;
  std::int64_t lines_visited = 0;
  std::int64_t lines_skipped = 0;
  std::int64_t lines_decoded = 0;
  std::int64_t lines_encoded = 0;
  UndoRecord undo{};  // filled only with SweepOptions::keep_undo
};

// One double-buffered sweep of `op` over `volume`: every voxel of the box
// (less the outer one-voxel border of the volume) is decided from the
// volume as it was before the sweep; neighbours outside the box are read.
//   erode:      UNSEEN with an EMPTY 6-neighbour becomes Element::empty()
//   dilate:     EMPTY with an UNSEEN 6-neighbour becomes Element::unseen()
//   erode-all:  SEEN or UNSEEN with an EMPTY 6-neighbour becomes empty()
//   dilate-all: EMPTY with a SEEN or UNSEEN 6-neighbour becomes unseen()
//   expand:     a voxel T that is not SEEN takes a copy of the element of a
//               SEEN 26-neighbour S with a normal n when
//               |dot(normalized(n), normalized(T - S))| < sin(tolerance),
//               i.e. the angle is within tolerance of 90 degrees (thesis
//               3.3.2, strict as its cos(112.5) < dot < cos(67.5)); of
//               several such S the last in x-fastest scan order (largest z,
//               then y, then x) wins, as in the thesis's sequential loop.
// Runs over z slabs on opts.threads threads; the result does not depend on
// the thread count. Cost: O(runs) per line of the box for lines skipped,
// O(dims.x) for the others. InputError for a tolerance outside (0, 90],
// negative threads, or a diffusion (a solve, not a sweep: diffuse()).
SweepResult sweep(volume::Volume& volume, Operator op, const SweepOptions& opts = {});

// ---------------------------------------------------------------------------
// Volumetric diffusion (Davis, Marschner, Garr, Levoy 2002; the thesis's
// volfill), constrained by the lines of sight and solved to convergence.
//
// The UNSEEN voxels of the box within `reach` face steps of a SEEN voxel
// (through UNSEEN voxels) take the solution of the discrete Laplace
// equation: every sweep of volfill's blur, run until nothing changes. SEEN
// voxels keep their distances; EMPTY voxels (carved, or labelled outside by
// a cut) and the space beyond the grid are held at +1 voxel, outside, so the
// carving constrains the result and no carved voxel ends up inside; UNSEEN
// voxels beyond the reach or the box pass no flux. Each such voxel becomes
// SEEN with weight 0, a distance derived rather than observed (volume.h),
// and no normal, so that extraction interpolates it like any distance and
// a later cut takes its side. A harmonic fill is nearly flat across a hole
// (docs/evidence/diffusion.md): the reach bounds how far it spreads, not an
// iteration count to guess.

struct DiffuseOptions {
  int reach = 8;                // voxels, [1, kMaxDiffuseReach]
  std::optional<Box> box = {};  // only voxels in the box may change (less the volume's border); none = all
  double tolerance = 1e-6;      // conjugate gradients (single precision) stop at this relative residual, (0, 1)
  bool keep_undo = false;       // return the replaced lines in DiffuseResult::undo
  // Normal-guided (recipe step diffuse-normal:N): the normals of the SEEN
  // voxels are carried into the band step by step (each voxel the mean of
  // its neighbours' from the step before), and each link between voxels,
  // the six faces and the twelve edges, conducts by how far it runs along
  // the tangent plane of the normal there: 1 along it, normal_conductance
  // across it (the tensor I - (1 - c) n n^T). The system stays symmetric
  // and definite. Where no normal reaches, the link is the plain one (faces
  // only), so without normals it is plain diffusion exactly. The new voxels
  // keep the carried normals. docs/evidence/diffusion.md measures it.
  bool normal_guided = false;
  float normal_conductance = 0.1f;  // across the tangent plane, relative to along it, (0, 1]
  ProgressFn progress = {};         // stage "diffuse"
};

// The options a recipe's diffusion step runs with, limited to `box`.
DiffuseOptions diffuse_options(const Step& step, std::optional<Box> box);

struct DiffuseResult {
  std::int64_t voxels_changed = 0;  // UNSEEN voxels given a distance
  std::int64_t unknowns = 0;        // the same: the solve's size
  int iterations = 0;               // conjugate-gradient iterations
  double residual = 0;              // relative residual reached
  bool converged = true;            // false: the iteration cap ended it (the result is still applied)
  UndoRecord undo{};
};

// Cost: the grown box held dense (about 10 bytes per voxel) and a sparse
// single-precision solve over the unknowns (about 60 bytes each; the whole
// bunny at 0.5 mm with reach 8: 2.8 s, 570 MB peak), so it is meant for a
// box or a hole (`ops --per-hole`) more than a whole statue. InputError
// for options out of range.
DiffuseResult diffuse(volume::Volume& volume, const DiffuseOptions& opts = {});

// Restores the lines of `record` (of the last sweep(s) applied to `volume`,
// undone newest first) so that the volume is as before those sweeps.
void undo(volume::Volume& volume, UndoRecord record);

// What apply_step did: the voxels changed, the replaced lines (with
// keep_undo: every sweep's, oldest first, for undo()), and for a diffusion
// the solve's figures (its undo moved into `undo`).
struct StepResult {
  std::int64_t voxels_changed = 0;
  UndoRecord undo{};
  std::optional<DiffuseResult> solve{};
};

// Applies one step in opts.box: its sweeps (sweep() with opts), or one
// diffuse() of its reach (normal-guided for diffuse-normal) in the same box.
// opts.progress is called with the operator's name after each sweep, or by
// the solve (stage "diffuse"). If it throws (a cancellation), the step's
// sweeps so far are undone and the exception passes on: the volume is as
// before the step (a solve writes nothing before its last report). The one
// path from a step to the volume: the recipes, `holefill ops`, the viewer
// and Python all call it. InputError for a count outside [1, the table's
// max_count] and as sweep() and diffuse().
StepResult apply_step(volume::Volume& volume, const Step& step, const SweepOptions& opts = {});

// Applies the steps in order to `volume`, each sweep reading the volume as
// it was before the sweep; a diffuse:N (diffuse-normal:N) step is one
// diffuse() of reach N (normal-guided) in the same box. Voxels on the volume's outer one-voxel border
// never change. Returns the number of voxels changed in all. InputError for
// a step with sweeps < 1 and as sweep().
std::int64_t apply_recipe(volume::Volume& volume, std::span<const Step> steps, const SweepOptions& opts = {});

// ---------------------------------------------------------------------------
// Recipe files: steps with boxes (`holefill ops --recipe FILE`, and the log
// the viewer exports). One step a line: "OP[:N]" as in parse_recipe,
// optionally followed by whitespace and "box=x0:x1,y0:y1,z0:z1" (inclusive
// voxel bounds; no box = the whole volume). Blank lines and lines starting
// with '#' are comments. Example:
//   # holefill recipe
//   erode:1 box=10:40,0:63,20:30
//   dilate:2

struct BoxedStep {
  Step step{};
  std::optional<Box> box = {};  // none = the whole volume
  friend bool operator==(const BoxedStep&, const BoxedStep&) = default;
};

// Parses a recipe file's text; InputError "SOURCE:LINE: ..." naming the
// line for an unknown operator, a bad count (as parse_recipe), a malformed
// or empty box, or anything else on the line.
std::vector<BoxedStep> parse_recipe_file(std::string_view text, std::string_view source);
// The text parse_recipe_file reads back to `steps`, one line a step, after
// a comment line.
std::string format_recipe_file(std::span<const BoxedStep> steps);

// Applies each step as apply_recipe does, in its own box (opts.box is
// replaced by the step's). Returns the voxels changed in all.
std::int64_t apply_recipe(volume::Volume& volume, std::span<const BoxedStep> steps, const SweepOptions& opts = {});

}  // namespace holefill::ops
