#pragma once
// Shaping the caps the cut made (fill.h).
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
// (CapRule::kAuto; docs/evidence/caps.md for the measurements behind the
// rule):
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

// InputError naming the field for options smooth_caps refuses: a
// continuity other than 1 or 2, thresholds outside the ranges above.
// smooth_caps calls it; so does the pipeline, before it merges.
void validate(const SmoothCapsOptions& opts);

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

}  // namespace holefill::fill
