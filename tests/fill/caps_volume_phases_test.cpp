// The phases of write_caps_to_volume (fill/detail/caps_volume.h) on small
// hand-made boxes: the caps of a pyramid pushed out of a square lid and the
// change of side between the two; the searches that put back a new speck
// (inside 6-connected, outside 26-connected) and a piece cut off.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "fill/detail/caps_volume.h"

namespace holefill::fill::detail {
namespace {

using volume::Element;

// Voxels of 1/1024 m, so that the positions below are exact in the grid.
constexpr double kVoxel = 1.0 / 1024;

Vec3f at_voxel(double x, double y, double z) {
  return {static_cast<float>(x * kVoxel), static_cast<float>(y * kVoxel), static_cast<float>(z * kVoxel)};
}

// A square lid at x = 2.5 over y, z in [1.5, 6.5], in four triangles round
// its centre (normals along +x, out of the space at x < 2.5); shaped, the
// centre moves to x = 6.5: a pyramid.
struct Pyramid {
  Mesh shaped;
  std::vector<Vec3f> cut;
};

Pyramid pyramid() {
  Pyramid p;
  p.shaped.positions = {at_voxel(6.5, 4, 4), at_voxel(2.5, 1.5, 1.5), at_voxel(2.5, 6.5, 1.5), at_voxel(2.5, 6.5, 6.5),
                        at_voxel(2.5, 1.5, 6.5)};
  p.shaped.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 1}};
  p.cut = p.shaped.positions;
  p.cut[0] = at_voxel(2.5, 4, 4);
  return p;
}

TEST(CapsVolumePhases, FindCapsJoinsTheMovedTrianglesInOneBox) {
  const Pyramid p = pyramid();
  const volume::Volume frame(Dims{10, 10, 10}, kVoxel, {0, 0, 0});
  const std::vector<Cap> caps = find_caps(p.shaped, p.cut, frame, 1);
  ASSERT_EQ(caps.size(), 1u);
  EXPECT_EQ(caps[0].triangles, (std::vector<std::uint32_t>{0, 1, 2, 3}));
  // x from floor(2.5) - 1 to ceil(6.5) + 1; y and z from floor(1.5) - 1 to ceil(6.5) + 1.
  EXPECT_EQ(caps[0].box, (Box{1, 8, 0, 8, 0, 8}));
  EXPECT_TRUE(caps[0].nearby.empty());

  // Nothing moved: no cap.
  EXPECT_TRUE(find_caps(p.shaped, p.shaped.positions, frame, 1).empty());
}

TEST(CapsVolumePhases, SideChangeIsTheSpaceBetweenTheCutAndTheShapedCap) {
  const Pyramid p = pyramid();
  const volume::Volume frame(Dims{10, 10, 10}, kVoxel, {0, 0, 0});
  const std::vector<Cap> caps = find_caps(p.shaped, p.cut, frame, 1);
  ASSERT_EQ(caps.size(), 1u);
  const Cap& cap = caps[0];
  const CapVoxels shape{cap.box, {}, {}, {}};
  const std::vector<std::int8_t> change = side_change(cap, p.shaped, p.cut, frame);
  ASSERT_EQ(change.size(), shape.count());

  // The axis of the pyramid: inside from the lid (x = 2.5) to the apex (6.5).
  for (int x = cap.box.x0; x <= cap.box.x1; ++x)
    EXPECT_EQ(change[shape.index(x, 4, 4)], (x >= 3 && x <= 6) ? 1 : 0) << "x " << x;
  // Beyond the lid's square nothing changes; nowhere does a voxel go out.
  int inside = 0;
  for (int z = cap.box.z0; z <= cap.box.z1; ++z)
    for (int y = cap.box.y0; y <= cap.box.y1; ++y)
      for (int x = cap.box.x0; x <= cap.box.x1; ++x) {
        const std::int8_t c = change[shape.index(x, y, z)];
        EXPECT_TRUE(c == 0 || c == 1);
        if (y < 2 || y > 6 || z < 2 || z > 6) {
          EXPECT_EQ(c, 0) << x << " " << y << " " << z;
        }
        inside += c;
      }
  // The pyramid holds 25 * 4 / 3 = 33.3 voxels' volume.
  EXPECT_GT(inside, 20);
  EXPECT_LT(inside, 50);

  // The cap pushed in instead (shaped and cut swapped): the opposite change.
  Mesh in = p.shaped;
  in.positions = p.cut;
  const std::vector<std::int8_t> reversed = side_change(cap, in, p.shaped.positions, frame);
  ASSERT_EQ(reversed.size(), change.size());
  for (std::size_t k = 0; k < change.size(); ++k) EXPECT_EQ(reversed[k], -change[k]) << k;
}

// A box of 5^3 voxels, all `fill` before and after, for the searches.
CapVoxels uniform_box(Element fill, int n = 5) {
  CapVoxels v;
  v.box = {0, n - 1, 0, n - 1, 0, n - 1};
  v.old_elements.assign(v.count(), fill);
  v.new_elements = v.old_elements;
  v.side_after.assign(v.count(), CapVoxels::kKeeps);
  return v;
}

TEST(CapsVolumePhases, NewInsideSpeckGoesBackUnlessFaceJoinedToTheInside) {
  // Inside: the slab x = 0 and the voxel (2, 2, 2); the caps add (1, 2, 2),
  // face-joined to the slab, and (3, 3, 2), joined to (2, 2, 2) by an edge
  // only: inside is 6-connected, so that one is a new piece.
  CapVoxels v = uniform_box(Element::empty());
  for (int z = 0; z < 5; ++z)
    for (int y = 0; y < 5; ++y) v.old_elements[v.index(0, y, z)] = Element::unseen();
  v.old_elements[v.index(2, 2, 2)] = Element::unseen();
  v.new_elements = v.old_elements;
  v.new_elements[v.index(1, 2, 2)] = Element::unseen();
  v.new_elements[v.index(3, 3, 2)] = Element::unseen();
  PaddedSides sides = padded_sides(v);
  EXPECT_TRUE(sides.flipped[sides.padded(v.index(1, 2, 2))]);
  EXPECT_FALSE(sides.flipped[sides.padded(v.index(2, 2, 2))]);

  CapsVolumeStats stats;
  revert_new_pieces(sides, v, stats);
  EXPECT_EQ(stats.reverted_voxels, 1);
  EXPECT_EQ(v.new_elements[v.index(1, 2, 2)], Element::unseen());
  EXPECT_EQ(v.new_elements[v.index(3, 3, 2)], Element::empty());
  EXPECT_EQ(sides.side[sides.padded(v.index(3, 3, 2))], PaddedSides::kOutside);
}

TEST(CapsVolumePhases, NewOutsideVoxelEdgeJoinedToTheOutsideStays) {
  // The mirror: outside is 26-connected, so a voxel made outside next to
  // an outside one by an edge is no new cavity; one with no outside
  // neighbour at all is.
  CapVoxels v = uniform_box(Element::unseen(), 7);
  v.old_elements[v.index(2, 2, 2)] = Element::empty();
  v.new_elements = v.old_elements;
  v.new_elements[v.index(3, 3, 2)] = Element::empty();
  v.new_elements[v.index(4, 4, 5)] = Element::empty();
  PaddedSides sides = padded_sides(v);
  CapsVolumeStats stats;
  revert_new_pieces(sides, v, stats);
  EXPECT_EQ(stats.reverted_voxels, 1);
  EXPECT_EQ(v.new_elements[v.index(3, 3, 2)], Element::empty());
  EXPECT_EQ(v.new_elements[v.index(4, 4, 5)], Element::unseen());
}

TEST(CapsVolumePhases, PieceCutOffGetsItsChangedNeighbourBack) {
  // Inside: the line x = 3..6 at (y, z) = (3, 3) of a 7^3 box, reaching its
  // face at x = 6. The caps make (4, 3, 3) outside, which leaves (3, 3, 3),
  // unchanged, enclosed by the outside: it goes back.
  // The line from x = `from`, cut at x = 4, and what reverting it did.
  struct Reverted {
    CapVoxels v;
    PaddedSides sides;
    CapsVolumeStats stats;
  };
  const auto revert_line_box = [](int from) {
    Reverted r{uniform_box(Element::empty(), 7), {}, {}};
    for (int x = from; x <= 6; ++x) r.v.old_elements[r.v.index(x, 3, 3)] = Element::unseen();
    r.v.new_elements = r.v.old_elements;
    r.v.new_elements[r.v.index(4, 3, 3)] = Element::empty();
    r.sides = padded_sides(r.v);
    revert_cut_off_parts(r.sides, r.v, r.stats);
    return r;
  };
  auto [v, sides, stats] = revert_line_box(3);
  EXPECT_EQ(stats.reverted_voxels, 1);
  EXPECT_EQ(v.new_elements[v.index(4, 3, 3)], Element::unseen());
  EXPECT_FALSE(sides.flipped[sides.padded(v.index(4, 3, 3))]);
  EXPECT_EQ(sides.side[sides.padded(v.index(4, 3, 3))], PaddedSides::kInside);

  // With the line reaching the other face too (x = 0..6), both halves
  // reach the box's faces: no piece is cut off in the box, nothing goes back.
  auto [through, through_sides, through_stats] = revert_line_box(0);
  EXPECT_EQ(through_stats.reverted_voxels, 0);
  EXPECT_EQ(through.new_elements[through.index(4, 3, 3)], Element::empty());
}

}  // namespace
}  // namespace holefill::fill::detail
