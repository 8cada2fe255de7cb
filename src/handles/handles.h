#pragma once
// holefill::handles: the handles (genus) of a filled volume: where each one
// is, how big, what evidence it crosses, and their removal by flipping only
// voxels whose evidence allows it.
//
// The solid. After filling, extraction (extract.h, Fill::kVrip) puts a voxel
// inside when its sample is negative: UNSEEN voxels, and SEEN voxels with a
// negative distance. The marching-cubes table keeps the two inside corners
// of an ambiguous face apart (mesh.h), so the mesh is the boundary of the
// inside voxels under 6-connectivity; two outside corners of a cube face are
// joined, those of a cube diagonal not, so the outside is 18-connected: the
// (6+, 18) pair of digital topology. Everything here uses that pair, and
// counts the Euler characteristic with the marching-cubes table itself
// (mesh::cube_euler_x4), so a voxel flip that is_simple() accepts leaves the
// mesh's genus and components unchanged, and every count here is the mesh's
// (tests/handles check both against the topology report on random volumes).
//
// Finding handles (after Zhou, Ju, Hu 2007, "Topology repair of solid models
// using skeletons", TopoMender, with the evidence of the merge added):
//   fill  the solid is grown by every flippable outside voxel within
//         `radius_voxels` of it, then thinned back by removing simple voxels,
//         farthest from the solid first. What remains of the growth are
//         plugs: one disk across each tunnel narrower than about twice the
//         radius, sitting at its narrowest place. A plug's rim is the tunnel
//         loop.
//   cut   symmetrically, every flippable inside voxel within the radius of
//         the outside is removed and the solid regrown by adding simple
//         voxels, deepest first. What stays out are membranes across the
//         thin handles; a membrane's rim is the handle loop.
// Each plug and membrane is checked on its own: applying it must raise the
// Euler characteristic (so lower the genus) without making a cavity,
// splitting a piece off or merging two. remove_handles can take its candidates from a
// Reeb-graph sweep instead, or from both, or from loops on the mesh
// (HandleMethod; docs/pipeline.md).
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "core/core.h"
#include "volume/volume.h"

namespace holefill::handles {

// ---------------------------------------------------------------------------
// Digital topology of the (6+, 18) pair

// A 3x3x3 neighbourhood as a bit mask: bit (dx+1) + 3 (dy+1) + 9 (dz+1) is
// set when voxel (dx, dy, dz) is inside. Bit 13 (the centre) is ignored.
using Cube = std::uint32_t;
inline constexpr int kCentreBit = 13;
constexpr int cube_bit(int dx, int dy, int dz) { return (dx + 1) + 3 * (dy + 1) + 9 * (dz + 1); }

// True if flipping the centre (in either direction) changes neither the
// 6-components, tunnels and cavities of the inside nor the 18-components of
// the outside (Bertrand 1994, topological numbers: one 6-component in the
// geodesic neighbourhood N_6^3 of the inside, one 18-component in N_18^2 of
// the outside).
bool is_simple(Cube cube);

// Half the change of the marching-cubes mesh's Euler characteristic when
// the centre goes from outside to inside (the opposite flip: the negative).
// With the pieces unchanged, the genus changes by minus this: +1 for a
// voxel that closes a tunnel, 0 for a simple voxel, -1 for one that opens a
// handle; +1 also for a new piece or a filled cavity.
int euler_change(Cube cube);

// ---------------------------------------------------------------------------
// The solid of a volume

// Topology of the inside voxels, counted the way the mesh counts it.
struct SolidTopology {
  std::int64_t components = 0;      // 6-connected pieces of the inside
  std::int64_t cavities = 0;        // 18-connected outside regions enclosed by the inside
  std::int64_t genus = 0;           // total genus of the boundary surfaces
  std::int64_t largest_voxels = 0;  // inside voxels of the largest piece
};

// The topology of the inside of `volume` (UNSEEN, and SEEN with a negative
// distance), equal to that of extract_mesh(volume, {.fill = kVrip}): its
// surfaces number components + cavities, its genus is `genus`. O(voxels).
SolidTopology solid_topology(const volume::Volume& volume);

// ---------------------------------------------------------------------------
// Handles

// What a voxel may be flipped across the surface for.
struct EvidenceRule {
  // UNSEEN voxels (before the cut): never observed, free to flip.
  bool flip_unseen = true;
  // SEEN voxels may be flipped against the sign of their distance when their
  // weight (summed scan confidence, volume.h) is below this: grazing views,
  // the tapered back of a ramp. 0 = never.
  float weak_seen_weight = 0.5f;
  // ... or when the surface passes closer to their centre than this (voxels):
  // their side is within the noise, and a flip moves the surface by less
  // than twice this. Tiny handles of the observed surface are made of such
  // voxels (docs/evidence/handles.md). 0 = never.
  float ambiguous_seen_voxels = 0.25f;
  // EMPTY voxels (carved by a line of sight) may be filled. Off by default:
  // a carving is direct evidence of free space.
  bool flip_empty = false;
  // ... except weak carving (merge::MergeResult::weak_evidence: one scan,
  // grazing its surface), where the weak-evidence volume is given.
  bool flip_weak_empty = true;
  // SEEN voxels whose scans disagree about their side (the weak-evidence
  // volume) may flip too.
  bool flip_disputed_seen = true;
  // A repair whose loop is shorter than this (metres) may flip any SEEN
  // voxel: a tunnel or a tube narrower than the scans' sample spacing was
  // not resolved by them, whatever the field says (evidence_rule_for sets
  // it from the volume's evidence). Strongly carved EMPTY voxels still
  // hold. 0 = none.
  double unresolved_loop_m = 0;
};

// The default rule for `volume`, from what its evidence records
// (volume::Evidence): ambiguous_seen_voxels widened to the scans'
// disagreement (in voxels) where that is larger, and unresolved_loop_m the
// loop round a tunnel one sample spacing wide (pi times the spacing). At
// fine voxels a quarter voxel is far below the scanner's noise, and the
// observed surface then has tiny handles of SEEN voxels whose side the scans
// do not agree on (docs/pipeline.md, "What may flip"). O(1).
EvidenceRule evidence_rule_for(const volume::Volume& volume, EvidenceRule base = {});

// An evidence rule that lets every voxel flip, for reporting every handle
// whatever it crosses.
inline constexpr EvidenceRule kAnyEvidence{.flip_unseen = true,
                                           .weak_seen_weight = 1e9f,
                                           .ambiguous_seen_voxels = 1e9f,
                                           .flip_empty = true,
                                           .flip_weak_empty = true,
                                           .flip_disputed_seen = true,
                                           .unresolved_loop_m = 0};

// Voxels by state before the cut, of a plug or membrane: the evidence its
// repair would overrule.
struct EvidenceCounts {
  std::int64_t empty = 0, unseen = 0, seen = 0;
  std::int64_t total() const { return empty + unseen + seen; }
};

enum class Repair { kFill, kCut };

// One way to remove a handle: a plug (fill) or a membrane (cut).
struct RepairSite {
  Repair repair = Repair::kFill;
  Vec3f position_m{};       // centroid, world metres
  Box box{};                // voxel bounds
  std::int64_t voxels = 0;  // voxels to flip
  double loop_m = 0;        // length of the rim loop (tunnel loop for a fill, handle loop for a cut)
  int loop_voxels = 0;      // the same in voxels (rim voxels)
  double area_m2 = 0;       // area of the plug or membrane (voxels x voxel face)
  EvidenceCounts evidence;  // what its voxels were before the cut
  bool allowed = false;     // every voxel may flip under the removal rule
  int genus_change = 0;     // applied alone: change of genus (-1 for one handle)
};

// One handle: the fill and the cut that remove it, where found.
struct Handle {
  Vec3f position_m{};
  std::optional<RepairSite> fill;  // tunnel loop (around the hole)
  std::optional<RepairSite> cut;   // handle loop (around the tube)
  // The one of the two that flips fewer voxels (a missing one is longer
  // than the search radius).
  const RepairSite& cheaper() const;
};

struct HandleSearchOptions {
  // Tunnels and tubes up to about twice this wide are found, voxels [1, 64].
  int radius_voxels = 8;
  EvidenceRule evidence = kAnyEvidence;           // voxels the search may use
  EvidenceRule removal_rule{};                    // the rule RepairSite::allowed is judged by
  const volume::Volume* weak_evidence = nullptr;  // merge::MergeResult::weak_evidence, if known
  ProgressFn progress{};                          // stage "handles"
};

struct HandleReport {
  SolidTopology before;         // of the volume as given
  std::vector<Handle> handles;  // located handles, smallest cheaper repair first
  std::int64_t unlocated = 0;   // genus not accounted for by located handles (larger than the radius)
  double voxel_size_m = 0;
};

// Locates the handles of the inside of `filled` (a volume after the cut, or
// any volume whose UNSEEN voxels are inside). `before_cut` tells which
// voxels were UNSEEN before filling, for the evidence: the volume before the
// cut, or its unseen_mask (only its UNSEEN voxels are read; SEEN voxels
// speak for themselves). nullptr: `filled` is its own evidence, and EMPTY
// voxels then count as carved. InputError for options out of range or
// volumes of different shapes.
HandleReport find_handles(const volume::Volume& filled, const volume::Volume* before_cut,
                          const HandleSearchOptions& opts = {});

// The evidence that find_handles and remove_handles need from a volume
// before its cut, at a few bytes a line: UNSEEN where `volume` is UNSEEN,
// EMPTY elsewhere (no SEEN payload).
volume::Volume unseen_mask(const volume::Volume& volume);

// How remove_handles finds its candidate repairs; each is then checked on
// its own in the same way (docs/evidence/handle-methods.md compares them).
enum class HandleMethod {
  kThinning,   // plugs and membranes left by thinning (TopoMender), above
  kReebSweep,  // the smallest slice cross-section on each cycle of a sweep's Reeb graphs (Wood et al. 2004)
  kBoth,       // the candidates of both, tried together smallest first
  kMeshLoops,  // cross-sections spanned by short non-separating loops on the mesh (Guskov, Wood 2001)
  kAll,        // the candidates of all three
};

struct HandleRemovalOptions {
  // Handles whose cheaper repair's loop is shorter than this are removed
  // (metres, > 0); see docs/pipeline.md for the default.
  double max_loop_m = 0.010;
  // If set: remove handles smallest first, whatever their size, until the
  // genus is this; max_loop_m is then ignored.
  std::optional<std::int64_t> genus_target{};
  EvidenceRule evidence{};
  const volume::Volume* weak_evidence = nullptr;  // merge::MergeResult::weak_evidence, if known
  // Which repairs may be used; both by default (each handle by the cheaper).
  bool allow_fill = true;
  bool allow_cut = true;
  HandleMethod method = HandleMethod::kThinning;
  // After the search among flippable voxels, search again among all voxels
  // around the sites that failed, and keep the sites the evidence allows
  // (remove_handles); false = the first search alone, for measuring what
  // the second adds.
  bool second_search = true;
  // Pieces of the inside smaller than this fraction of the largest are made
  // outside (specks); enclosed outside cavities are filled. 0 = keep every
  // piece and cavity.
  double min_piece_fraction = 0.01;
  // When genus is left, locate the remaining handles and say why each was
  // kept (HandleRemovalStats::kept): one more search of the result, as wide
  // as the removal's, which costs about as much as the first search
  // (docs/evidence/handles.md).
  bool explain_kept = true;
  // Worker threads of the dense passes (0 = all cores); the searches
  // themselves are sequential.
  int threads = 0;
  ProgressFn progress{};
};

// InputError naming the field for options remove_handles refuses: a
// max_loop_m that is no length > 0, a min_piece_fraction outside [0, 1], a
// negative genus_target. remove_handles calls it; so does the pipeline,
// before it merges.
void validate(const HandleRemovalOptions& opts);

// Why remove_handles left a handle.
enum class KeptReason {
  kForbidden,      // a repair short enough exists, but it crosses voxels the evidence holds
  kLoopTooLong,    // every repair's loop is at least max_loop_m: a handle of the object, by the rule
  kTargetReached,  // genus_target was reached first
  kNoRepair,       // the allowed repair, applied alone, would split a piece or make a cavity
};
std::string_view name(KeptReason reason);  // "forbidden voxels", "loop too long", ...

struct KeptHandle {
  Handle handle;  // as find_handles reports it on the result, judged by the removal's evidence rule
  KeptReason reason = KeptReason::kForbidden;
};

struct HandleRemovalStats {
  SolidTopology before, after;
  // Plugs and membranes under the threshold, tried cheapest first (none:
  // a solid of genus 0 is not searched).
  std::int64_t candidate_sites = 0;
  std::int64_t removed_by_fill = 0;
  std::int64_t removed_by_cut = 0;
  std::int64_t flipped_voxels = 0;  // by the repairs
  std::vector<RepairSite> applied;  // in the order applied
  std::int64_t specks_removed = 0;  // pieces made outside
  std::int64_t speck_voxels = 0;
  std::int64_t cavities_filled = 0;
  std::int64_t cavity_voxels = 0;
  // With explain_kept (else empty) and genus left: the handles of the result, each with
  // why it was kept, smallest first; kept_unlocated counts the genus that
  // the search (as wide as the removal's) did not locate: handles wider
  // than it.
  std::vector<KeptHandle> kept;
  std::int64_t kept_unlocated = 0;
  int search_radius_voxels = 0;  // the searches' radius (16 with a genus target, else search_radius_for)
};

// The search radius, voxels, that locates every tunnel and tube whose loop
// is shorter than max_loop_m (about max_loop_m / pi wide), in [2, 32]: the
// one remove_handles uses, and `holefill handles` by default.
int search_radius_for(double max_loop_m, double voxel_size_m);

// Removes specks, cavities and the handles allowed by `opts` from `filled`
// in place, flipping only voxels the evidence rule allows (see
// find_handles). Flips write UNSEEN for inside and EMPTY for outside, and a
// SEEN voxel keeps its weight and normal with its distance's sign reversed.
HandleRemovalStats remove_handles(volume::Volume& filled, const volume::Volume* before_cut,
                                  const HandleRemovalOptions& opts = {});

// ---------------------------------------------------------------------------
// Meshes

// The solid of a closed mesh (world metres) as a volume of voxel_size_m:
// voxel centres inside the mesh (by the parity of crossings along x) are
// UNSEEN, the rest EMPTY, with `margin_voxels` of outside all round. A mesh
// carries no evidence, so find_handles should be given a volume of all
// UNSEEN as before_cut (evidence_free_like). InputError for an empty mesh,
// a voxel that is not finite > 0, or more than kMaxDimension voxels a side
// (messages about the mesh, without its name: the caller adds it).
volume::Volume solid_of_mesh(const Mesh& mesh, double voxel_size_m, int margin_voxels = 2);

// The grid solid_of_mesh makes for `mesh`, found from its vertices alone
// (O(vertices), nothing large allocated); InputError as solid_of_mesh.
struct MeshSolidGrid {
  Dims dims;
  std::array<double, 3> origin_m{};  // world metres of voxel (0, 0, 0)
};
MeshSolidGrid solid_grid_of_mesh(const Mesh& mesh, double voxel_size_m, int margin_voxels = 2);

// The peak memory of solid_of_mesh on `mesh`, bytes: the volume's line
// index and at most one crossing per lattice point of each face's (y, z)
// box. O(faces); InputError as solid_of_mesh.
std::uint64_t estimate_solid_of_mesh_bytes(const Mesh& mesh, double voxel_size_m, int margin_voxels = 2);

// A volume of the shape of `volume`, every voxel UNSEEN: evidence that
// allows every flip.
volume::Volume evidence_free_like(const volume::Volume& volume);

}  // namespace holefill::handles
