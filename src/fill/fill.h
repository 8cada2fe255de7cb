#pragma once
// holefill::fill: closing the holes of a merged volume by labelling its
// UNSEEN voxels inside or outside with a minimum s-t cut.
//
// Why: VRIP's hole filler treats every UNSEEN voxel as solid, so the surface
// also forms wherever UNSEEN space meets carved space, including all the
// space no line of sight crossed (behind and below the object): flat sheets
// run out to the volume's border and the genus goes up. Flooding the UNSEEN
// space from the border fails too: it leaks into the object through its
// holes. A minimum cut instead finds the smallest surface (in voxel faces)
// that separates what is known to be outside from what is known to be
// inside, which caps each hole with a near-minimal patch and labels the
// unobserved space around the object outside.
//
// The graph: one node per UNSEEN voxel; terminals are the other voxels:
// EMPTY voxels, SEEN voxels in front of the surface (distance > 0) and the
// space beyond the grid's border are the source (outside); SEEN voxels on or
// behind the surface (distance <= 0) are the sink (inside). Every voxel face
// between an UNSEEN voxel and another voxel (or the border) costs one. UNSEEN
// voxels on the source side of the minimum cut become EMPTY; the rest stay
// UNSEEN, which extraction with the VRIP rule treats as inside, so the
// extracted mesh is closed.
//
// Failure cases (documented in docs/pipeline.md): a hole wider than the
// object is thick behind it may be cut "through" the object instead of
// capped; a true tunnel whose two mouths the scanner saw but whose inside it
// did not is closed if capping it costs less than its wall; UNSEEN pockets
// sealed by SEEN voxels all around stay inside.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/core.h"
#include "mesh/mesh.h"
#include "volume/volume.h"

namespace holefill::fill {

struct MinCutOptions {
  // Only UNSEEN voxels in the box are nodes; UNSEEN voxels outside it keep
  // their state and count as sink (inside). None = the whole volume.
  std::optional<Box> box{};
  // 1: solve the cut exactly on the voxel grid. f in [2, 8]: coarse to fine:
  // first solve with the UNSEEN voxels of each f^3 block tied together, then
  // solve exactly again only in the blocks next to the coarse cut (and those
  // touching both sides), the other UNSEEN voxels keeping their block's
  // label. Memory and time then follow the cut's area instead of the UNSEEN
  // volume; the cut found is at most what the exact cut would be where the
  // coarse cut is right, and differs from it only where the exact cut runs
  // more than f voxels away from the coarse one. 0 = automatic: 4 when the
  // box holds more than kExactLimit UNSEEN voxels, else 1.
  int coarse_factor = 0;
  int threads = 0;        // worker threads, 0 = all cores; the result is the same for any count
  ProgressFn progress{};  // stage "min-cut"
};

// Above this many UNSEEN voxels, coarse_factor 0 goes coarse to fine.
inline constexpr std::int64_t kExactLimit = 2'000'000;

struct MinCutStats {
  std::int64_t unseen = 0;        // UNSEEN voxels in the box
  std::int64_t nodes = 0;         // of those, nodes of the exact (fine) graph
  std::int64_t coarse_nodes = 0;  // blocks in the coarse graph (0 if exact)
  std::int64_t outside = 0;       // UNSEEN voxels labelled outside (now EMPTY)
  std::int64_t cut_faces = 0;     // value of the final cut (voxel faces)
  std::size_t graph_bytes = 0;    // peak bytes held by a graph
  int coarse_factor = 1;          // the factor used
  // Seconds in each step: the coarse problem (built and solved), building
  // the exact graph, its maximum flow, and relabelling the volume.
  double coarse_s = 0, build_s = 0, flow_s = 0, relabel_s = 0;
};

// Labels the UNSEEN voxels by the minimum cut described above and turns
// those on the outside into EMPTY, in place. Deterministic: the outside set
// is the set of nodes reachable from the source in the residual graph of a
// maximum flow (the unique smallest minimum-cut source side). InputError for
// an empty box or a coarse_factor outside [0, 8].
MinCutStats fill_mincut(volume::Volume& volume, const MinCutOptions& opts = {});

// ---------------------------------------------------------------------------
// The holes a fill closed: in a filled volume (UNSEEN = inside, EMPTY =
// outside, as fill_mincut leaves it), the surface the fill made runs between
// UNSEEN voxels and EMPTY ones (or the grid's border). Derived distances
// (SEEN of weight 0: diffusion, or the shaped caps of a kept volume) are
// fill too, inside where the distance is < 0 and outside where it is >= 0,
// as extraction sees them (volume::inside_when_filled).
// A hole is a connected part of that surface: the inside fill voxels with an
// outside face neighbour, joined by 26-adjacency. Its rim is where it meets
// the observed surface: its voxels with an observed SEEN voxel (weight > 0)
// among their 26 neighbours.
struct Hole {
  int id = 0;                    // 0 = the largest (by area), then by area down
  Box box{};                     // voxel bounds of its surface voxels, inclusive
  std::array<Vec3f, 2> box_m{};  // the same in world metres (voxel centres)
  Vec3f center_m{};              // mean of its surface voxels' centres, metres
  std::int64_t voxels = 0;       // its surface voxels (inside fill with an outside face neighbour)
  std::int64_t faces = 0;        // inside-outside voxel faces: its area in voxel faces
  double area_m2 = 0;            // faces * voxel^2 (the staircase's area: up to sqrt 3 times the smooth one)
  // Its voxels next to SEEN (the band where the fill meets the observed
  // surface, a few voxels wide: a count, not a length); 0 = a surface
  // detached from the scans.
  std::int64_t rim_voxels = 0;
};

// The holes of `filled`, largest first. Cost: one pass over the volume with
// three dense slices of states in memory, plus a few words per surface
// voxel.
std::vector<Hole> find_holes(const volume::Volume& filled);

// ---------------------------------------------------------------------------
// Shaping the caps: the cut decides which voxels are inside, so it fixes
// each cap's topology, but its surface is the least-area one in voxel
// faces: a flat lid with a staircase rim. smooth_caps keeps the mesh's
// connectivity (so its topology) and moves only the vertices of the caps:
// every vertex that lies neither on a grid edge between two SEEN voxels of
// weight > 0 nor on an edge to outside the grid, i.e. every vertex placed by
// the fill (or by a derived distance, ops::diffuse) rather than by an
// observed one. A cap is the set of such vertices joined by edges; its rim
// is the observed vertices next to it.
//
// Each cap takes the shape its rim and the observed surface round it imply
// (CapRule::kAuto; docs/pipeline.md, "Shaping the caps", for how the rule
// was chosen):
// - planar, where the rim lies in a plane and the observed surface meets
//   that plane at a crease (at planar_min_rim_angle_deg or more) running
//   straight toward it (|turn| <= planar_max_turn): a base that stood on a
//   table. The cap is that plane, at the lid's median height (where the
//   carving ended), its vertices a Tutte embedding in it, with a sharp edge
//   at the rim;
// - curved elsewhere: faired against the observed surface round it
//   (mesh::fair_vertices), so it leaves the rim with the rim's tangent plane
//   and curvature (a sphere's cap, a torus seen from above);
// - the cut's lid, where neither can be made within the bounds below.
//
// The bounds every shaped cap keeps, else it falls back (curved -> planar
// where the rim is planar -> lid) and the report says why:
// - no vertex more than half a voxel inside carved space (its nearest voxel
//   and that voxel's six neighbours all carved EMPTY by lines of sight), nor
//   outside the grid where the grid is a bound. Vertices that enter it are
//   held where the cut put them and the cap's displacement is blended down
//   to them over a few rings, in rounds until none is left (at most 16); a
//   cap that still enters carved space falls back to its lid;
// - no vertex moved from the lid by more than the rim's radius plus a
//   voxel, nor farther from the rim's centre than 1.25 times its largest
//   radius plus a voxel (a hemisphere is the most a round rim warrants);
// - no vertex beyond the box of the observed vertices grown by two voxels,
//   unless the surface curves toward closing over the hole (turn > 0);
// - no fold: no zero-area cap triangle, no two cap triangles sharing an edge
//   bent by more than 150 degrees (a flip) unless the lid already was; the
//   free corners of a fold are held and blended round as carved space is;
//   in a planar cap, every triangle faces the plane's outside. Curved caps
//   move along one direction over a height field and planar ones are
//   embeddings, so a cap that passes does not cross itself (crossings with
//   the rest of the mesh are not tested).
enum class CapRule {
  kAuto,    // per cap: planar, curved or the lid, as above
  kCurved,  // every cap curved (faired), with the same bounds
};

enum class CapShape { kCurved, kPlanar, kLid };

struct SmoothCapsOptions {
  CapRule rule = CapRule::kAuto;
  int continuity = 2;  // of curved caps, as mesh::FairOptions
  // A rim is planar when its RMS distance to its best-fit plane is at most
  // this many voxels plus 2 % of its radius, [0, 4].
  float planar_rim_rms_voxels = 0.5f;
  // The crease a planar cap needs: the angle between the observed surface's
  // normal at the rim and the plane's normal, degrees, [0, 90]; 90 is a
  // wall meeting the plane at a right angle.
  float planar_min_rim_angle_deg = 60;
  // How straight the surface must run toward a planar rim: the change of
  // that angle per unit length, times the rim's radius (radians), >= 0.
  // A sphere missing a cap of half angle t turns by sin(t), a cylinder's
  // side by 0.
  float planar_max_turn = 0.3f;
  // Whether caps must stay within the grid (within half a voxel of its
  // outer voxel centres), as within carved space: true where the grid is a
  // box the user chose; false where it is only the scans' box plus a
  // margin, which a hole's true surface may leave (a sphere's cap whose
  // top returned no data rises above the highest scan point), within the
  // reach bound above.
  bool grid_is_bound = true;
  int threads = 0;        // 0 = all cores; the mesh does not depend on it
  ProgressFn progress{};  // stage "caps"
};

// One cap as smooth_caps shaped it.
struct CapReport {
  int id = 0;  // caps numbered by area, 0 = the largest (as find_holes numbers holes)
  CapShape shape = CapShape::kLid;
  std::string reason;        // why it took that shape, in words
  Vec3f center_m{};          // the centre of its rim, world metres
  double area_m2 = 0;        // its triangles' area as shaped
  double rim_radius_m = 0;   // RMS distance of its rim from the centre
  double rim_rms_m = 0;      // RMS distance of its rim to the rim's plane
  double rim_angle_deg = 0;  // as planar_min_rim_angle_deg
  double turn = 0;           // as planar_max_turn
  double max_move_m = 0;     // largest move of a vertex from the cut's lid
  std::size_t vertices = 0;  // free vertices
};

struct SmoothCapsStats {
  std::size_t caps = 0;             // regions of cap vertices
  std::size_t cap_vertices = 0;     // vertices free to move
  std::size_t pinned_vertices = 0;  // held where the cut put them, out of carved space or a fold
  std::size_t kept_caps = 0;        // caps left as the cut made them (CapShape::kLid)
  std::size_t planar_caps = 0, curved_caps = 0;
  double max_move_m = 0;        // largest distance a vertex moved
  std::vector<CapReport> list;  // every cap, largest first
};

// Shapes the caps of `mesh`, extracted from `filled` (fill_mincut's result,
// after any handle removal) with extract::Fill::kVrip. `before_cut` tells
// which voxels were UNSEEN before filling (the volume before the cut, or its
// handles::unseen_mask): an EMPTY voxel of `filled` that was not UNSEEN then
// was carved. InputError for volumes of different shapes or frames or an
// option out of range.
SmoothCapsStats smooth_caps(Mesh& mesh, const volume::Volume& filled, const volume::Volume& before_cut,
                            const SmoothCapsOptions& opts = {});

// ---------------------------------------------------------------------------
// The shaped caps, written back into the filled volume, so that a kept
// volume (reconstruct --keep-volume) holds the caps' shape and not the
// cut's flat lids: extracting it again gives the caps smooth_caps made.
//
// The caps are the triangles of `capped` with a vertex that smooth_caps
// moved (its position differs from `cut_positions`, the positions
// extraction gave it). Each cap as cut and as shaped share their border (its
// vertices did not move), so the two close a region whose voxels change
// side: the difference of the two caps' winding numbers, counted along
// lines of voxels as signed crossings. Near the shaped surface (within
// band_voxels of a cap triangle or of the observed triangles round it) a
// voxel takes its signed distance to that surface as a derived distance (a
// SEEN voxel of weight 0, volume.h), with the nearest triangle's normal;
// farther, it takes its side alone (UNSEEN inside, EMPTY outside), as the
// cut's labels are. A connected set of voxels that would change side
// without touching a voxel already on that side (a new speck or cavity,
// where two sheets of a cap come within a voxel) is put back.
//
// Only voxels the fill decided change: those UNSEEN in `before_cut` (as
// smooth_caps takes it: the volume before the cut, or its
// handles::unseen_mask) and derived ones. Observed SEEN voxels and carved
// EMPTY ones keep their values, so a cap that smooth_caps let round off a
// step of carved space by less than half a voxel is held there by the
// carving, as in the mesh.
//
// Cost: per cap, its box (the cap as cut and as shaped, grown by the band)
// held dense at a few bytes a voxel, the cap's triangles per line of the
// box, and the nearby triangles over their grown boxes; plus one pass over
// the mesh to find the nearby triangles. Nothing in proportion to the
// volume. InputError for volumes of different shapes or frames, positions
// that do not match the mesh, or a band outside [1, 4]. Growing the grid
// (grow_grid, only where a cap leaves it) copies the volume's lines once.
struct CapsVolumeOptions {
  // Half-width of the band of derived distances, voxels, [1, 4]. 1.5 covers
  // every grid edge the surface crosses (both ends lie within a voxel of
  // it) with half a voxel to spare.
  float band_voxels = 1.5f;
  // Grow the grid where a cap leaves it (as smooth_caps lets caps do where
  // the grid is not a bound): EMPTY voxels are added on the sides it leaves
  // by, enough to hold the cap and its band, and the origin moves so that
  // every voxel keeps its world position. false: the grid's border cuts
  // such a cap off, flat.
  bool grow_grid = true;
};

struct CapsVolumeStats {
  std::size_t caps = 0;             // regions of moved triangles
  std::int64_t derived_voxels = 0;  // voxels given a new derived distance
  std::int64_t made_inside = 0;     // fill voxels that were outside and are now inside
  std::int64_t made_outside = 0;    // ... inside and are now outside
  // Voxels added to the grid before and after it along x, y and z (grow_grid).
  std::array<int, 6> grown{0, 0, 0, 0, 0, 0};
  // Voxels where the crossings disagree with the voxel's side (caps that
  // cross each other): kept as they were.
  std::int64_t inconsistent_voxels = 0;
  // Voxels put back because, changed, they would have made a new piece or
  // cavity (touching no voxel already on their new side).
  std::int64_t reverted_voxels = 0;
  // Caps left as the cut made them because, shaped, they would have added a
  // handle (the marching-cubes Euler characteristic of their box dropped):
  // where a faired cap passes within a voxel of the observed surface, its
  // band's signs can join the two by a voxel.
  std::size_t caps_kept_flat = 0;
};

CapsVolumeStats write_caps_to_volume(volume::Volume& filled, const Mesh& capped, std::span<const Vec3f> cut_positions,
                                     const volume::Volume& before_cut, const CapsVolumeOptions& opts = {});

}  // namespace holefill::fill
