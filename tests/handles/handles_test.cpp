#include "handles/handles.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "extract/extract.h"
#include "handles/detail/mesh_loops.h"
#include "handles/detail/reeb_sweep.h"
#include "handles/detail/solid_grid.h"
#include "mesh/mesh.h"
#include "shapes/shapes.h"
#include "synth/synth.h"

namespace holefill::handles {
namespace {

using volume::Element;
using volume::Volume;

// A volume whose inside is given voxel by voxel (UNSEEN inside, EMPTY out).
Volume binary_volume(Dims d, const std::vector<std::uint8_t>& inside, double voxel = 1.0) {
  Volume v(d, voxel, {0, 0, 0}, Element::empty());
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      for (int x = 0; x < d.x; ++x)
        line[x] = inside[x + std::size_t(d.x) * (y + std::size_t(d.y) * z)] ? Element::unseen() : Element::empty();
      v.write_line(y, z, line);
    }
  return v;
}

mesh::TopologyReport mesh_report(const Volume& v) {
  return mesh::topology_report(extract::extract_mesh(v, {.fill = extract::Fill::kVrip, .threads = 1}));
}

Cube cube_at(const std::vector<std::uint8_t>& inside, Dims d, int x, int y, int z) {
  Cube c = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int a = x + dx, b = y + dy, e = z + dz;
        if (a < 0 || b < 0 || e < 0 || a >= d.x || b >= d.y || e >= d.z) continue;
        if (inside[a + std::size_t(d.x) * (b + std::size_t(d.y) * e)]) c |= Cube{1} << cube_bit(dx, dy, dz);
      }
  return c;
}

TEST(DigitalTopology, IsolatedAndInteriorVoxelsAreNotSimple) {
  EXPECT_FALSE(is_simple(0));                                 // a new piece
  EXPECT_FALSE(is_simple(~Cube{0} & ((Cube{1} << 27) - 1)));  // a new cavity
  EXPECT_TRUE(is_simple(Cube{1} << cube_bit(1, 0, 0)));       // a bump on a face
  EXPECT_FALSE(is_simple(Cube{1} << cube_bit(1, 1, 0)));      // only an edge neighbour: a new 6-piece
  EXPECT_EQ(euler_change(0), 1);
  EXPECT_EQ(euler_change(Cube{1} << cube_bit(1, 0, 0)), 0);
  // Joining two face neighbours on opposite sides closes nothing but joins
  // two pieces: the outside's Euler characteristic drops.
  EXPECT_EQ(euler_change((Cube{1} << cube_bit(1, 0, 0)) | (Cube{1} << cube_bit(-1, 0, 0))), -1);
}

// is_simple remembers its answers per thread: two threads asking about the
// same neighbourhoods in opposite orders, far more of them than it keeps,
// must agree on each, and the random neighbourhoods must include both kinds.
TEST(DigitalTopology, RememberedAnswersAreTheAnswers) {
  std::mt19937 rng(5);
  std::vector<Cube> cubes(300'000);
  for (std::size_t k = 0; k < cubes.size(); ++k) {
    // Mostly near-surface shapes (a random plane's side), some noise.
    const float a = std::uniform_real_distribution<float>(-1, 1)(rng),
                b = std::uniform_real_distribution<float>(-1, 1)(rng);
    Cube c = 0;
    for (int bit = 0; bit < 27; ++bit) {
      const int dx = bit % 3 - 1, dy = bit / 3 % 3 - 1, dz = bit / 9 - 1;
      const bool side = dz + a * dx + b * dy < 0.3f;
      c |= Cube(side != (rng() % 16 == 0)) << bit;
    }
    cubes[k] = k % 7 == 0 ? cubes[k / 2] : c;  // repeats
  }
  auto answers = [&](bool reversed) {
    std::vector<std::uint8_t> out(cubes.size());
    std::thread worker([&] {
      for (std::size_t n = 0; n < cubes.size(); ++n) {
        const std::size_t k = reversed ? cubes.size() - 1 - n : n;
        out[k] = is_simple(cubes[k]);
      }
    });
    worker.join();
    return out;
  };
  const std::vector<std::uint8_t> forward = answers(false), backward = answers(true);
  EXPECT_EQ(forward, backward);
  const auto simple = std::count(forward.begin(), forward.end(), 1);
  EXPECT_GT(simple, 1000);
  EXPECT_LT(simple, static_cast<std::ptrdiff_t>(cubes.size()) - 1000);
}

// The (6, 26) pair is the one the marching-cubes table implements: on random
// volumes, a simple flip leaves the mesh's genus and pieces alone, and
// every flip changes the mesh's Euler characteristic by twice the outside's.
TEST(DigitalTopology, MatchesTheMarchingCubesMeshOnRandomFlips) {
  std::mt19937 rng(7);
  const Dims d{6, 6, 6};
  int simple = 0, not_simple = 0;
  for (int trial = 0; trial < 600; ++trial) {
    std::bernoulli_distribution coin(trial % 3 == 0 ? 0.3 : (trial % 3 == 1 ? 0.5 : 0.7));
    std::vector<std::uint8_t> inside(static_cast<std::size_t>(d.count()));
    for (auto& v : inside) v = coin(rng);
    std::uniform_int_distribution<int> at(0, 5);
    const int x = at(rng), y = at(rng), z = at(rng);
    const mesh::TopologyReport before = mesh_report(binary_volume(d, inside));
    const Cube c = cube_at(inside, d, x, y, z);
    const std::size_t i = x + std::size_t(d.x) * (y + std::size_t(d.y) * z);
    const int chi_change = inside[i] ? -euler_change(c) : euler_change(c);
    inside[i] ^= 1;
    const mesh::TopologyReport after = mesh_report(binary_volume(d, inside));
    ASSERT_TRUE(before.is_closed && after.is_closed);
    EXPECT_EQ(after.euler - before.euler, 2 * chi_change) << "trial " << trial;
    if (is_simple(c)) {
      ++simple;
      EXPECT_EQ(*after.genus, *before.genus) << "trial " << trial;
      EXPECT_EQ(after.components, before.components) << "trial " << trial;
    } else {
      ++not_simple;
    }
  }
  EXPECT_GT(simple, 50);
  EXPECT_GT(not_simple, 50);
}

// The grid in blocks against a plain array of the same flags: a ball (its
// core and the box's corners are shared blocks) with a cube of random
// voxels (blocks of their own), in a grid whose sizes end inside a block.
// Reads, rows, the 27 neighbours of every voxel, writes, and a transform
// over all flags agree with the array; only the blocks written to get
// storage of their own.
TEST(SolidGrid, BlocksHoldWhatADenseArrayHolds) {
  std::mt19937 rng(11);
  const Dims d{101, 99, 97};
  std::vector<std::uint8_t> inside(static_cast<std::size_t>(d.count()));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y)
      for (int x = 0; x < d.x; ++x) {
        const bool noisy = x >= 30 && x < 40 && y >= 30 && y < 40 && z >= 30 && z < 40;
        inside[x + std::size_t(d.x) * (y + std::size_t(d.y) * z)] =
            noisy ? std::uniform_int_distribution<int>(0, 1)(rng)
                  : (x - 50) * (x - 50) + (y - 49) * (y - 49) + (z - 48) * (z - 48) < 40 * 40;
      }
  const Volume v = binary_volume(d, inside);
  detail::SolidGrid grid(v, nullptr, kAnyEvidence, 3);
  const int nx = grid.nx(), ny = grid.ny(), nz = grid.nz();
  // The reference: the same flags, x fastest, from the volume's inside.
  std::vector<std::uint8_t> dense(std::size_t(nx) * ny * nz);
  auto at = [&](int x, int y, int z) -> std::uint8_t& {
    return dense[x + std::size_t(nx) * (y + std::size_t(ny) * z)];
  };
  const auto o = grid.offset();
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const int vx = x + o[0], vy = y + o[1], vz = z + o[2];
        const bool in_volume = vx >= 0 && vy >= 0 && vz >= 0 && vx < d.x && vy < d.y && vz < d.z;
        const bool in = in_volume && inside[vx + std::size_t(d.x) * (vy + std::size_t(d.y) * vz)];
        std::uint8_t& f = at(x, y, z);
        f = static_cast<std::uint8_t>(
            (in_volume ? static_cast<int>(in ? volume::State::kUnseen : volume::State::kEmpty) : detail::kBeyond)
            << detail::kEvidenceShift);
        if (in) f |= detail::kInside | detail::kOrigInside;
        if (in_volume) f |= detail::kFlippable;  // kAnyEvidence: everything in the volume may flip
      }
  // The uniform regions (the ball's core, the box's corners) are shared.
  const std::size_t own_blocks = grid.own_blocks();
  EXPECT_GT(own_blocks, 0u);
  EXPECT_LT(own_blocks * 512, dense.size() * 2 / 3);
  auto expect_same = [&](const std::string& when) {
    std::vector<std::uint8_t> row(static_cast<std::size_t>(nx));
    int wrong = 0;
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y) {
        grid.read_row(y, z, row.data());
        const detail::SolidGrid::Row view = grid.row(y, z);
        for (int x = 0; x < nx; ++x) {
          const std::size_t i = grid.index(x, y, z);
          ASSERT_EQ(grid.coords(i), (std::array<int, 3>{x, y, z}));
          wrong += grid[i] != at(x, y, z) || row[x] != at(x, y, z) || view[x] != at(x, y, z);
          if (x % 8 == 0 && x + 8 <= nx) {
            std::uint64_t word = 0;
            for (int k = 0; k < 8; ++k) word |= std::uint64_t{at(x + k, y, z)} << (8 * k);
            wrong += view.word(x) != word;
          }
          if (x == 0 || y == 0 || z == 0 || x == nx - 1 || y == ny - 1 || z == nz - 1) continue;
          const auto around = grid.neighbourhood(i);
          for (int b = 0; b < 27; ++b) {
            const std::uint8_t want = at(x + b % 3 - 1, y + b / 3 % 3 - 1, z + b / 9 - 1);
            wrong += around[b] != want || grid[i + grid.neighbour_offsets()[b]] != want;
          }
        }
      }
    EXPECT_EQ(wrong, 0) << when;
  };
  expect_same("as built");

  // Writes: a flag set far from the noise, in a few voxels.
  for (int k = 0; k < 40; ++k) {
    const int x = std::uniform_int_distribution<int>(0, nx - 1)(rng),
              y = std::uniform_int_distribution<int>(0, ny - 1)(rng),
              z = std::uniform_int_distribution<int>(0, nz - 1)(rng);
    grid.toggle(grid.index(x, y, z), detail::kInside);
    at(x, y, z) ^= detail::kInside;
    grid.add(grid.index(x, y, z), detail::kMark);
    at(x, y, z) |= detail::kMark;
  }
  expect_same("after writes");
  EXPECT_GT(grid.own_blocks(), own_blocks);
  EXPECT_LE(grid.own_blocks(), own_blocks + 40);
  grid.transform_flags([](std::uint64_t w) { return w & ~(detail::kEveryByte * detail::kMark); });
  for (std::uint8_t& f : dense) f &= ~detail::kMark;
  expect_same("after a transform");
}

TEST(SolidTopology, EqualsTheMeshReportOnRandomVolumes) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const Dims d{3 + trial % 5, 4 + trial % 3, 5};
    std::bernoulli_distribution coin(0.3 + 0.4 * (trial % 4) / 3.0);
    std::vector<std::uint8_t> inside(static_cast<std::size_t>(d.count()));
    for (auto& v : inside) v = coin(rng);
    const Volume v = binary_volume(d, inside);
    const SolidTopology t = solid_topology(v);
    const mesh::TopologyReport r = mesh_report(v);
    EXPECT_EQ(t.genus, *r.genus) << "trial " << trial;
    EXPECT_EQ(static_cast<std::size_t>(t.components + t.cavities), r.components) << "trial " << trial;
  }
}

Volume scanned(shapes::Kind kind, float voxel) {
  synth::SynthOptions o;
  o.shape = kind;
  o.voxel = voxel;
  o.views = 40;
  return synth::synthesize(o);
}

TEST(SolidTopology, KnownShapes) {
  EXPECT_EQ(solid_topology(scanned(shapes::Kind::kSphere, 0.1f)).genus, 0);
  EXPECT_EQ(solid_topology(scanned(shapes::Kind::kTorus, 0.1f)).genus, 1);
  EXPECT_EQ(solid_topology(scanned(shapes::Kind::kDoubleTorus, 0.1f)).genus, 2);
  EXPECT_EQ(solid_topology(scanned(shapes::Kind::kTripleTorus, 0.1f)).genus, 3);
}

TEST(FindHandles, TorusHasOneHandleWithBothLoopsAtTheRightPlaces) {
  const float voxel = 0.05f;
  const Volume v = scanned(shapes::Kind::kTorus, voxel);
  const HandleReport r = find_handles(v, nullptr, {.radius_voxels = 16});
  EXPECT_EQ(r.before.genus, 1);
  ASSERT_EQ(r.handles.size(), 1u);
  EXPECT_EQ(r.unlocated, 0);
  const Handle& h = r.handles[0];
  ASSERT_TRUE(h.fill && h.cut);
  // The plug spans the hole (centre at the origin, radius 0.65); the
  // membrane crosses the tube (radius 0.35) on the ring of radius 1.
  EXPECT_LT(std::hypot(h.fill->position_m.x, h.fill->position_m.y), voxel);
  EXPECT_LT(std::abs(h.fill->position_m.z), 0.35f);
  const Vec3f c = h.cut->position_m;
  EXPECT_NEAR(std::hypot(c.x, c.y), 1.0f, 2 * voxel);
  EXPECT_NEAR(c.z, 0.0f, 2 * voxel);
  EXPECT_NEAR(h.fill->loop_m, 2 * M_PI * 0.65, 0.25 * 2 * M_PI * 0.65);
  EXPECT_NEAR(h.cut->loop_m, 2 * M_PI * 0.35, 0.25 * 2 * M_PI * 0.35);
  EXPECT_EQ(&h.cheaper(), &*h.cut);  // the tube is thinner than the hole
  EXPECT_EQ(h.fill->genus_change, -1);
  EXPECT_EQ(h.cut->genus_change, -1);
}

TEST(FindHandles, KnownGenusGivesThatManyHandles) {
  for (auto [kind, genus] :
       {std::pair{shapes::Kind::kSphere, 0}, {shapes::Kind::kDoubleTorus, 2}, {shapes::Kind::kTripleTorus, 3}}) {
    const HandleReport r = find_handles(scanned(kind, 0.05f), nullptr, {.radius_voxels = 16});
    EXPECT_EQ(r.before.genus, genus);
    EXPECT_EQ(static_cast<int>(r.handles.size()), genus);
    EXPECT_EQ(r.unlocated, 0);
  }
}

// Applying one repair alone lowers the genus by exactly one, as the mesh
// counts it.
TEST(RemoveHandles, GenusTargetRemovesHandlesOneByOne) {
  const Volume original = scanned(shapes::Kind::kTripleTorus, 0.05f);
  for (int target = 2; target >= 0; --target) {
    Volume v = original;
    const HandleRemovalStats s = remove_handles(v, nullptr, {.genus_target = target, .evidence = kAnyEvidence});
    EXPECT_EQ(s.before.genus, 3);
    EXPECT_EQ(s.after.genus, target);
    EXPECT_EQ(static_cast<int>(s.applied.size()), 3 - target);
    const mesh::TopologyReport r = mesh_report(v);
    EXPECT_TRUE(r.is_closed);
    EXPECT_EQ(r.components, 1u);
    EXPECT_EQ(*r.genus, target);
  }
}

// The torus seen all round, but for a slab |y - y_mid| <= 1 voxel on the +x
// side that was never seen: before the cut it is UNSEEN; after it, its
// inside stays UNSEEN and its outside is EMPTY.
struct UnseenSlab {
  Volume before, filled;
  int y_mid;
};
UnseenSlab unseen_slab(const Volume& seen_all_round) {
  UnseenSlab out{seen_all_round, seen_all_round, seen_all_round.dims().y / 2};
  const Dims d = out.before.dims();
  std::vector<Element> was(static_cast<std::size_t>(d.x)), now(static_cast<std::size_t>(d.x));
  for (int z = 0; z < d.z; ++z)
    for (int y = out.y_mid - 1; y <= out.y_mid + 1; ++y) {
      out.before.read_line(y, z, was);
      now = was;
      for (int x = d.x / 2; x < d.x; ++x) {
        const bool inside =
            was[x].state == volume::State::kUnseen || (was[x].state == volume::State::kSeen && was[x].distance_q < 0);
        was[x] = Element::unseen();
        now[x] = inside ? Element::unseen() : Element::empty();
      }
      out.before.write_line(y, z, was);
      out.filled.write_line(y, z, now);
    }
  return out;
}

// The evidence decides: a torus seen all round keeps its handle even when
// genus 0 is asked for; the same torus whose tube was never seen across a
// thin slab loses it there, by a cut through the unseen voxels only.
TEST(RemoveHandles, OnlyVoxelsTheEvidenceAllowsAreFlipped) {
  const float voxel = 0.05f;
  const Volume seen_all_round = scanned(shapes::Kind::kTorus, voxel);
  {
    Volume v = seen_all_round;
    const HandleRemovalStats s = remove_handles(v, nullptr, {.genus_target = 0});
    EXPECT_EQ(s.after.genus, 1);
    EXPECT_TRUE(s.applied.empty());
  }
  // A slab |y| <= 1 voxel on the +x side was never seen: before the cut it
  // is UNSEEN; after it, its inside stays UNSEEN and its outside is EMPTY.
  const auto [before, filled, y_mid] = unseen_slab(seen_all_round);
  const Dims d = before.dims();
  std::vector<Element> was(static_cast<std::size_t>(d.x)), now(static_cast<std::size_t>(d.x));
  // Only UNSEEN voxels may flip here (SEEN voxels near the surface would
  // otherwise let the membrane spill a voxel past the slab).
  Volume v = filled;
  const EvidenceRule unseen_only{.weak_seen_weight = 0, .ambiguous_seen_voxels = 0};
  const HandleRemovalStats s = remove_handles(v, &before, {.genus_target = 0, .evidence = unseen_only});
  EXPECT_EQ(s.after.genus, 0);
  ASSERT_EQ(s.applied.size(), 1u);
  EXPECT_EQ(s.applied[0].repair, Repair::kCut);
  EXPECT_EQ(s.applied[0].evidence.seen, 0);  // it crossed only what was unseen
  EXPECT_GT(s.applied[0].position_m.x, 0.5f);
  const mesh::TopologyReport r = mesh_report(v);
  EXPECT_TRUE(r.is_closed);
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(*r.genus, 0);
  // The cheap evidence (unseen_mask) gives the same repair as the volume.
  Volume with_mask = filled;
  const Volume mask = unseen_mask(before);
  remove_handles(with_mask, &mask, {.genus_target = 0, .evidence = unseen_only});
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      v.read_line(y, z, was);
      with_mask.read_line(y, z, now);
      ASSERT_EQ(was, now) << "line " << y << ", " << z;
    }
  // Voxels outside the slab are untouched.
  std::vector<Element> a(static_cast<std::size_t>(d.x)), b(static_cast<std::size_t>(d.x));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      if (std::abs(y - y_mid) <= 1) continue;
      v.read_line(y, z, a);
      filled.read_line(y, z, b);
      ASSERT_EQ(a, b) << "line " << y << ", " << z;
    }
}

// Carved voxels are never flipped, unless the merge marked their carving
// weak: a torus whose hole was carved can have it filled only there.
TEST(RemoveHandles, WeakCarvingIsTheOnlyEmptyThatMayBeFilled) {
  const Volume torus = scanned(shapes::Kind::kTorus, 0.05f);
  const Dims d = torus.dims();
  // Weak: the carved voxels of the slab |z| <= 1 voxel (the hole's middle).
  Volume weak(d, torus.voxel_size_m(), torus.origin_m(), Element::empty());
  std::vector<Element> line(static_cast<std::size_t>(d.x)), mask(static_cast<std::size_t>(d.x));
  for (int z = d.z / 2 - 1; z <= d.z / 2 + 1; ++z)
    for (int y = 0; y < d.y; ++y) {
      torus.read_line(y, z, line);
      for (int x = 0; x < d.x; ++x)
        mask[x] = line[x].state == volume::State::kEmpty ? Element::unseen() : Element::empty();
      weak.write_line(y, z, mask);
    }
  // SEEN voxels may flip here (a plug must cross the SEEN band in front of
  // the wall too); fills only, so that the tube is not cut instead.
  const EvidenceRule seen_too{.weak_seen_weight = 1e9f};
  Volume kept = torus;
  EXPECT_EQ(remove_handles(kept, nullptr, {.genus_target = 0, .evidence = seen_too, .allow_cut = false}).after.genus,
            1);
  Volume filled = torus;
  const HandleRemovalStats s = remove_handles(
      filled, nullptr, {.genus_target = 0, .evidence = seen_too, .weak_evidence = &weak, .allow_cut = false});
  EXPECT_EQ(s.after.genus, 0);
  ASSERT_EQ(s.applied.size(), 1u);
  EXPECT_EQ(s.applied[0].repair, Repair::kFill);
  EXPECT_GT(s.applied[0].evidence.empty, 0);
  EXPECT_EQ(*mesh_report(filled).genus, 0);
  // The rule can refuse weak carving too.
  Volume refused = torus;
  const EvidenceRule strict{.weak_seen_weight = 1e9f, .flip_weak_empty = false};
  EXPECT_EQ(remove_handles(refused, nullptr,
                           {.genus_target = 0, .evidence = strict, .weak_evidence = &weak, .allow_cut = false})
                .after.genus,
            1);
}

TEST(RemoveHandles, SpecksAndCavitiesGoWhateverTheEvidence) {
  const Dims d{24, 24, 24};
  std::vector<std::uint8_t> inside(static_cast<std::size_t>(d.count()), 0);
  auto at = [&](int x, int y, int z) -> std::uint8_t& {
    return inside[x + std::size_t(d.x) * (y + std::size_t(d.y) * z)];
  };
  for (int z = 2; z < 16; ++z)
    for (int y = 2; y < 16; ++y)
      for (int x = 2; x < 16; ++x) at(x, y, z) = 1;  // the object
  at(8, 8, 8) = 0;                                   // a one-voxel cavity in it
  at(20, 20, 20) = at(21, 20, 20) = 1;               // a speck
  Volume v = binary_volume(d, inside);
  const HandleRemovalStats s = remove_handles(v, nullptr, {});
  EXPECT_EQ(s.before.components, 2);
  EXPECT_EQ(s.before.cavities, 1);
  EXPECT_EQ(s.specks_removed, 1);
  EXPECT_EQ(s.speck_voxels, 2);
  EXPECT_EQ(s.cavities_filled, 1);
  EXPECT_EQ(s.cavity_voxels, 1);
  EXPECT_EQ(s.after.components, 1);
  EXPECT_EQ(s.after.cavities, 0);
  EXPECT_EQ(mesh_report(v).components, 1u);
  // With min_piece_fraction 0 both stay.
  Volume kept = binary_volume(d, inside);
  const HandleRemovalStats k = remove_handles(kept, nullptr, {.min_piece_fraction = 0});
  EXPECT_EQ(k.after.components, 2);
  EXPECT_EQ(mesh_report(kept).components, 3u);
}

TEST(SolidOfMesh, TorusMeshGivesItsGenusAndHandle) {
  const shapes::Shape torus{.kind = shapes::Kind::kTorus};
  const Volume v = solid_of_mesh(shapes::shape_mesh(torus, 0.05f), 0.05);
  const Volume evidence = evidence_free_like(v);
  const HandleReport r = find_handles(v, &evidence, {.radius_voxels = 16});
  EXPECT_EQ(r.before.genus, 1);
  EXPECT_EQ(r.before.components, 1);
  ASSERT_EQ(r.handles.size(), 1u);
  EXPECT_TRUE(r.handles[0].cheaper().allowed);
}

// ---------------------------------------------------------------------------
// The Reeb-graph sweep (handles/detail/reeb_sweep.h, HandleMethod::kReebSweep)

// A solid torus of voxels centred in a cube of side n: ring radius `ring`,
// tube radius `tube` (voxels), its ring in the plane perpendicular to `axis`.
std::vector<std::uint8_t> voxel_torus(int n, int axis, double ring, double tube) {
  std::vector<std::uint8_t> inside(static_cast<std::size_t>(n) * n * n, 0);
  const double c = (n - 1) / 2.0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const std::array<double, 3> p{x - c, y - c, z - c};
        const double along = p[axis];
        const double across = std::hypot(p[(axis + 1) % 3], p[(axis + 2) % 3]);
        if (std::hypot(across - ring, along) <= tube) inside[x + std::size_t(n) * (y + std::size_t(n) * z)] = 1;
      }
  return inside;
}

void expect_genus_everywhere(const Volume& v, std::int64_t genus, const std::string& what) {
  EXPECT_EQ(solid_topology(v).genus, genus) << what;
  const mesh::TopologyReport r = mesh_report(v);
  EXPECT_TRUE(r.is_closed) << what;
  EXPECT_EQ(r.components, 1u) << what;
  ASSERT_TRUE(r.genus) << what;
  EXPECT_EQ(*r.genus, genus) << what;
}

// A sweep along the torus's axis meets its hole as an outside disk in the
// middle slices: a cycle of the outside's graph, closed by a fill of the
// smallest disk. A sweep across it meets the tube twice: a cycle of the
// inside's graph, broken by a cut through one tube section.
TEST(ReebSweep, EachGraphSeesTheTorusFromItsSide) {
  const int n = 40;
  const double ring = 12, tube = 5;
  for (int axis = 0; axis < 3; ++axis) {
    const Volume v = binary_volume({n, n, n}, voxel_torus(n, axis, ring, tube));
    const detail::SolidGrid grid(v, nullptr, kAnyEvidence, 2);
    for (int sweep = 0; sweep < 3; ++sweep) {
      const std::string what = "torus axis " + std::to_string(axis) + ", sweep " + std::to_string(sweep);
      const auto cuts = detail::reeb_sweep_sites(grid, Repair::kCut, sweep, 1 << 20);
      const auto fills = detail::reeb_sweep_sites(grid, Repair::kFill, sweep, 1 << 20);
      if (sweep == axis) {
        EXPECT_TRUE(cuts.empty()) << what;
        ASSERT_EQ(fills.size(), 1u) << what;
        for (std::size_t i : fills[0]) EXPECT_FALSE(grid.is_inside(i)) << what;
        // The hole's narrowest disk, radius ring - tube.
        const double disk = M_PI * (ring - tube) * (ring - tube);
        EXPECT_NEAR(static_cast<double>(fills[0].size()), disk, 0.15 * disk) << what;
      } else {
        EXPECT_TRUE(fills.empty()) << what;
        ASSERT_EQ(cuts.size(), 1u) << what;
        for (std::size_t i : cuts[0]) EXPECT_TRUE(grid.is_inside(i)) << what;
        // A tube section square to the tube.
        const double disk = M_PI * tube * tube;
        EXPECT_NEAR(static_cast<double>(cuts[0].size()), disk, 0.15 * disk) << what;
      }
    }
    // Nothing larger than max_voxels is offered.
    EXPECT_TRUE(detail::reeb_sweep_sites(grid, Repair::kCut, (axis + 1) % 3, 40).empty());
    EXPECT_TRUE(detail::reeb_sweep_sites(grid, Repair::kFill, axis, 100).empty());
  }
}

// A ring that lies in two slices only: a U in one and an upside-down U in
// the next, touching at both tips. The graph along z has one edge between
// the two; the second contact is what makes it a cycle.
TEST(ReebSweep, TwoContactsBetweenTwoSlicesAreACycle) {
  const Dims d{9, 7, 9};
  std::vector<std::uint8_t> inside(static_cast<std::size_t>(d.count()), 0);
  auto set = [&](int x, int y, int z) { inside[x + std::size_t(d.x) * (y + std::size_t(d.y) * z)] = 1; };
  for (int x = 2; x <= 6; ++x) {
    set(x, 2, 4);
    set(x, 4, 5);
  }
  for (int z : {4, 5}) {
    set(2, 3, z);
    set(6, 3, z);
  }
  Volume v = binary_volume(d, inside);
  ASSERT_EQ(solid_topology(v).genus, 1);
  const detail::SolidGrid grid(v, nullptr, kAnyEvidence, 2);
  const auto cuts = detail::reeb_sweep_sites(grid, Repair::kCut, 2, 1 << 20);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_EQ(cuts[0].size(), 7u);  // one of the two U's
  const HandleRemovalStats s = remove_handles(
      v, nullptr,
      {.genus_target = 0, .evidence = kAnyEvidence, .method = HandleMethod::kReebSweep, .min_piece_fraction = 0});
  EXPECT_EQ(s.after.genus, 0);
}

// Through remove_handles, by fills only, by cuts only and by both, the torus
// in each of the three planes loses its handle, as the mesh counts it.
TEST(ReebSweep, RemovesTheHandleOfATorusInEachPlane) {
  const int n = 40;
  for (int axis = 0; axis < 3; ++axis)
    for (int allowed = 0; allowed < 3; ++allowed) {
      const std::string what = "torus axis " + std::to_string(axis) + ", repairs " + std::to_string(allowed);
      Volume v = binary_volume({n, n, n}, voxel_torus(n, axis, 12, 5));
      const HandleRemovalStats s = remove_handles(v, nullptr,
                                                  {.genus_target = 0,
                                                   .evidence = kAnyEvidence,
                                                   .allow_fill = allowed != 2,
                                                   .allow_cut = allowed != 1,
                                                   .method = HandleMethod::kReebSweep});
      EXPECT_EQ(s.before.genus, 1) << what;
      EXPECT_EQ(s.after.genus, 0) << what;
      ASSERT_EQ(s.applied.size(), 1u) << what;
      EXPECT_EQ(s.applied[0].genus_change, -1) << what;
      // Both allowed: the tube section (about 79 voxels) is cheaper than the
      // hole's disk (about 154).
      EXPECT_EQ(s.applied[0].repair, allowed == 1 ? Repair::kFill : Repair::kCut) << what;
      expect_genus_everywhere(v, 0, what);
    }
}

// Genus 1 to 3 solids lose every handle to `method`, each repair one
// handle, as the mesh counts it: with a genus target, and with a loop
// threshold generous for the model (about 3 m across, tubes' loops 2 pi
// 0.35 m); a threshold of 1 m, under the tubes' loops, removes nothing.
void expect_known_genus_goes_to_zero(HandleMethod method, double generous_loop_m) {
  for (auto [kind, genus] :
       {std::pair{shapes::Kind::kTorus, 1}, {shapes::Kind::kDoubleTorus, 2}, {shapes::Kind::kTripleTorus, 3}}) {
    const Volume original = scanned(kind, 0.05f);
    const std::string what = "genus " + std::to_string(genus);
    {
      Volume v = original;
      const HandleRemovalStats s =
          remove_handles(v, nullptr, {.genus_target = 0, .evidence = kAnyEvidence, .method = method});
      EXPECT_EQ(s.before.genus, genus) << what;
      EXPECT_EQ(s.after.genus, 0) << what;
      EXPECT_EQ(static_cast<int>(s.applied.size()), genus) << what;
      for (const RepairSite& r : s.applied) EXPECT_EQ(r.genus_change, -1) << what;
      expect_genus_everywhere(v, 0, what);
    }
    {
      Volume v = original;
      const HandleRemovalStats s =
          remove_handles(v, nullptr, {.max_loop_m = generous_loop_m, .evidence = kAnyEvidence, .method = method});
      EXPECT_EQ(s.after.genus, 0) << what;
      expect_genus_everywhere(v, 0, what);
    }
    {
      Volume v = original;
      const HandleRemovalStats s =
          remove_handles(v, nullptr, {.max_loop_m = 1.0, .evidence = kAnyEvidence, .method = method});
      EXPECT_EQ(s.after.genus, genus) << what;
      EXPECT_TRUE(s.applied.empty()) << what;
    }
  }
}

TEST(ReebSweep, KnownGenusGoesToZeroAsTheMeshCountsIt) {
  expect_known_genus_goes_to_zero(HandleMethod::kReebSweep, 20);
}

TEST(ReebSweep, GenusTargetStopsThere) {
  const Volume original = scanned(shapes::Kind::kTripleTorus, 0.05f);
  for (int target = 2; target >= 1; --target) {
    Volume v = original;
    const HandleRemovalStats s = remove_handles(
        v, nullptr, {.genus_target = target, .evidence = kAnyEvidence, .method = HandleMethod::kReebSweep});
    EXPECT_EQ(s.after.genus, target);
    EXPECT_EQ(static_cast<int>(s.applied.size()), 3 - target);
    expect_genus_everywhere(v, target, "target " + std::to_string(target));
  }
}

// Both methods' candidates together: still one repair per handle.
TEST(ReebSweep, BothMethodsTogetherRemoveEachHandleOnce) {
  Volume v = scanned(shapes::Kind::kTripleTorus, 0.05f);
  const HandleRemovalStats s =
      remove_handles(v, nullptr, {.genus_target = 0, .evidence = kAnyEvidence, .method = HandleMethod::kBoth});
  EXPECT_EQ(s.after.genus, 0);
  EXPECT_EQ(s.applied.size(), 3u);
  expect_genus_everywhere(v, 0, "both");
}

// The evidence rule holds for the sweep's sites too: a torus seen all round
// keeps its handle.
TEST(ReebSweep, OnlyVoxelsTheEvidenceAllowsAreFlipped) {
  Volume v = scanned(shapes::Kind::kTorus, 0.05f);
  const HandleRemovalStats s = remove_handles(v, nullptr, {.genus_target = 0, .method = HandleMethod::kReebSweep});
  EXPECT_EQ(s.after.genus, 1);
  EXPECT_TRUE(s.applied.empty());
}

// Whatever the sweep proposes, the topology after the repairs is the mesh's.
TEST(ReebSweep, ResultAgreesWithTheMeshOnRandomVolumes) {
  std::mt19937 rng(5);
  int lowered = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Dims d{6 + trial % 5, 7 + trial % 3, 8};
    std::bernoulli_distribution coin(0.45 + 0.2 * (trial % 3) / 2.0);
    std::vector<std::uint8_t> inside(static_cast<std::size_t>(d.count()));
    for (auto& x : inside) x = coin(rng);
    Volume v = binary_volume(d, inside);
    const HandleRemovalStats s =
        remove_handles(v, nullptr, {.genus_target = 0, .evidence = kAnyEvidence, .method = HandleMethod::kReebSweep});
    const SolidTopology t = solid_topology(v);
    const mesh::TopologyReport r = mesh_report(v);
    EXPECT_EQ(s.after.genus, t.genus) << "trial " << trial;
    EXPECT_EQ(t.genus, *r.genus) << "trial " << trial;
    EXPECT_EQ(static_cast<std::size_t>(t.components + t.cavities), r.components) << "trial " << trial;
    EXPECT_LE(s.after.genus, s.before.genus) << "trial " << trial;
    EXPECT_EQ(s.after.components, s.before.components - s.specks_removed) << "trial " << trial;
    lowered += s.after.genus < s.before.genus;
  }
  EXPECT_GT(lowered, 10);  // the sweep did something
}

// ---------------------------------------------------------------------------
// Loops on the mesh (handles/detail/mesh_loops.h, HandleMethod::kMeshLoops)

// A torus in each plane: the search finds a non-separating loop, drops the
// loops of the front's pinholes, and a generous threshold (voxels are 1 m
// here; the tube's loop is 2 pi 5, the hole's 2 pi 7) removes the handle,
// by a cut or, with cuts not allowed, by a fill.
TEST(MeshLoops, RemovesTheHandleOfATorusInEachPlane) {
  const int n = 40;
  for (int axis = 0; axis < 3; ++axis) {
    const Volume original = binary_volume({n, n, n}, voxel_torus(n, axis, 12, 5));
    {
      const detail::SolidGrid grid(original, nullptr, kAnyEvidence, 2);
      const auto [sites, stats] = detail::mesh_loop_sites(grid, true, true, 1.3 * 60);
      EXPECT_GE(stats.loops, 1) << "axis " << axis;
      EXPECT_GT(stats.seeds, 10) << "axis " << axis;
      EXPECT_FALSE(sites.empty()) << "axis " << axis;
      for (const auto& site : sites)
        for (std::size_t i : site.voxels) EXPECT_EQ(grid.is_inside(i), site.repair == Repair::kCut);
    }
    for (int allowed = 0; allowed < 3; ++allowed) {
      const std::string what = "torus axis " + std::to_string(axis) + ", repairs " + std::to_string(allowed);
      Volume v = original;
      const HandleRemovalStats s = remove_handles(v, nullptr,
                                                  {.max_loop_m = 60,
                                                   .evidence = kAnyEvidence,
                                                   .allow_fill = allowed != 2,
                                                   .allow_cut = allowed != 1,
                                                   .method = HandleMethod::kMeshLoops});
      EXPECT_EQ(s.before.genus, 1) << what;
      EXPECT_EQ(s.after.genus, 0) << what;
      ASSERT_EQ(s.applied.size(), 1u) << what;
      EXPECT_EQ(s.applied[0].genus_change, -1) << what;
      if (allowed != 0) {
        EXPECT_EQ(s.applied[0].repair, allowed == 1 ? Repair::kFill : Repair::kCut) << what;
      }
      expect_genus_everywhere(v, 0, what);
    }
  }
}

TEST(MeshLoops, KnownGenusGoesToZeroAsTheMeshCountsIt) { expect_known_genus_goes_to_zero(HandleMethod::kMeshLoops, 4); }

// A thick torus (tube loop 2 pi 10, hole loop 2 pi 8 voxels) keeps its
// handle under a threshold shorter than both, and loses it above them.
TEST(MeshLoops, ThickTubeKeepsItsHandle) {
  const int n = 64;
  const Volume original = binary_volume({n, n, n}, voxel_torus(n, 2, 18, 10));
  Volume v = original;
  HandleRemovalStats s =
      remove_handles(v, nullptr, {.max_loop_m = 40, .evidence = kAnyEvidence, .method = HandleMethod::kMeshLoops});
  EXPECT_EQ(s.before.genus, 1);
  EXPECT_EQ(s.after.genus, 1);
  EXPECT_TRUE(s.applied.empty());
  v = original;
  s = remove_handles(v, nullptr, {.max_loop_m = 90, .evidence = kAnyEvidence, .method = HandleMethod::kMeshLoops});
  EXPECT_EQ(s.after.genus, 0);
  expect_genus_everywhere(v, 0, "thick torus, generous threshold");
}

// The evidence holds: a torus seen all round keeps its handle; one whose
// tube was never seen across a slab |y| <= 1 voxel on the +x side loses it
// there, through unseen voxels only.
TEST(MeshLoops, OnlyVoxelsTheEvidenceAllowsAreFlipped) {
  const Volume seen_all_round = scanned(shapes::Kind::kTorus, 0.05f);
  {
    Volume v = seen_all_round;
    const HandleRemovalStats s = remove_handles(v, nullptr, {.genus_target = 0, .method = HandleMethod::kMeshLoops});
    EXPECT_EQ(s.after.genus, 1);
    EXPECT_TRUE(s.applied.empty());
  }
  const auto [before, filled, y_mid] = unseen_slab(seen_all_round);
  const Dims d = before.dims();
  Volume v = filled;
  const EvidenceRule unseen_only{.weak_seen_weight = 0, .ambiguous_seen_voxels = 0};
  const HandleRemovalStats s =
      remove_handles(v, &before, {.genus_target = 0, .evidence = unseen_only, .method = HandleMethod::kMeshLoops});
  EXPECT_EQ(s.after.genus, 0);
  ASSERT_EQ(s.applied.size(), 1u);
  EXPECT_EQ(s.applied[0].evidence.seen, 0);
  EXPECT_GT(s.applied[0].position_m.x, 0.5f);
  expect_genus_everywhere(v, 0, "unseen slab");
  std::vector<Element> a(static_cast<std::size_t>(d.x)), b(static_cast<std::size_t>(d.x));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      if (std::abs(y - y_mid) <= 1) continue;
      v.read_line(y, z, a);
      filled.read_line(y, z, b);
      ASSERT_EQ(a, b) << "line " << y << ", " << z;
    }
}

// Whatever the loops propose, the topology after the repairs is the mesh's.
TEST(MeshLoops, ResultAgreesWithTheMeshOnRandomVolumes) {
  std::mt19937 rng(7);
  int lowered = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Dims d{6 + trial % 5, 7 + trial % 3, 8};
    std::bernoulli_distribution coin(0.45 + 0.2 * (trial % 3) / 2.0);
    std::vector<std::uint8_t> inside(static_cast<std::size_t>(d.count()));
    for (auto& x : inside) x = coin(rng);
    Volume v = binary_volume(d, inside);
    const HandleRemovalStats s =
        remove_handles(v, nullptr, {.genus_target = 0, .evidence = kAnyEvidence, .method = HandleMethod::kMeshLoops});
    const SolidTopology t = solid_topology(v);
    const mesh::TopologyReport r = mesh_report(v);
    EXPECT_EQ(s.after.genus, t.genus) << "trial " << trial;
    EXPECT_EQ(t.genus, *r.genus) << "trial " << trial;
    EXPECT_EQ(static_cast<std::size_t>(t.components + t.cavities), r.components) << "trial " << trial;
    EXPECT_LE(s.after.genus, s.before.genus) << "trial " << trial;
    // No site made a piece or a cavity of its own (a voxel joined to its
    // new side by a corner only would, and try_apply would count it).
    EXPECT_EQ(s.after.components, s.before.components - s.specks_removed) << "trial " << trial;
    EXPECT_EQ(s.after.cavities, 0) << "trial " << trial;
    lowered += s.after.genus < s.before.genus;
  }
  EXPECT_GT(lowered, 10);  // the loops did something
}

// The second search (around the first one's failures, among every voxel,
// keeping what the evidence allows) on random solids with random anchors,
// well-seen SEEN voxels that may not flip: it only ever removes more, never
// flips an anchor, and the genus it reports is the mesh's.
TEST(RemoveHandles, SecondSearchRemovesMoreAndFlipsNoAnchor) {
  std::mt19937 rng(3);
  int helped = 0, anchored_trials = 0;
  for (int trial = 0; trial < 80; ++trial) {
    const Dims d{8 + trial % 4, 8 + trial % 3, 8};
    std::bernoulli_distribution coin(0.45 + 0.15 * (trial % 3) / 2.0), anchor(0.25);
    Volume v(d, 1.0, {0, 0, 0}, Element::empty());
    std::vector<Element> line(static_cast<std::size_t>(d.x));
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y) {
        for (int x = 0; x < d.x; ++x) {
          const bool inside = coin(rng);
          // Anchors: weight 1 and the surface a voxel away, both beyond the rule's limits.
          line[x] = anchor(rng) ? Element::seen(inside ? -1.0f : 1.0f, 1.0f, {0, 0, 1})
                                : (inside ? Element::unseen() : Element::empty());
        }
        v.write_line(y, z, line);
      }
    const Volume before = v;
    // Every inside voxel but the anchors was UNSEEN before the cut; the
    // outside ones were carved (EMPTY), which may not flip either.
    const Volume evidence = unseen_mask(before);
    Volume first = before, both = before;
    const HandleRemovalOptions base{.genus_target = 0, .min_piece_fraction = 0};
    HandleRemovalOptions first_only = base;
    first_only.second_search = false;
    const HandleRemovalStats a = remove_handles(first, &evidence, first_only);
    const HandleRemovalStats b = remove_handles(both, &evidence, base);
    EXPECT_LE(b.after.genus, a.after.genus) << "trial " << trial;
    helped += b.after.genus < a.after.genus;
    anchored_trials += a.after.genus > 0;
    const mesh::TopologyReport r = mesh_report(both);
    EXPECT_EQ(b.after.genus, *r.genus) << "trial " << trial;
    // No anchor and no carved voxel changed.
    std::vector<Element> was(static_cast<std::size_t>(d.x)), now(static_cast<std::size_t>(d.x));
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y) {
        before.read_line(y, z, was);
        both.read_line(y, z, now);
        for (int x = 0; x < d.x; ++x)
          if (was[x].state != volume::State::kUnseen) {
            ASSERT_EQ(was[x], now[x]) << "trial " << trial << " at " << x;
          }
      }
  }
  EXPECT_GT(anchored_trials, 10);  // the anchors left work for a second search
  EXPECT_GT(helped, 40);           // and it did much of it (77 of 80 when written)
}

// A slab of SEEN voxels inside (distance -1 voxel, weight 1) pierced by a
// column one voxel wide of SEEN voxels outside (+1 voxel, weight 1): a
// tunnel that the evidence rule holds voxel by voxel, found only by the
// third search, which lets it go when the scans' sample spacing says no scan
// could resolve a tunnel that narrow.
Volume pierced_slab(double spacing_m) {
  const Dims d{16, 16, 6};
  Volume v(d, 0.001, {0, 0, 0}, Element::empty());
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  for (int z = 1; z <= 4; ++z)
    for (int y = 2; y <= 13; ++y) {
      for (int x = 0; x < d.x; ++x) {
        const bool slab = x >= 2 && x <= 13;
        const bool hole = x == 8 && y == 8;
        line[x] = !slab ? Element::empty() : Element::seen(hole ? 1.0f : -1.0f, 1.0f, {0, 0, 1});
      }
      v.write_line(y, z, line);
    }
  v.set_evidence({.scan_spacing_m = spacing_m});
  return v;
}

TEST(RemoveHandles, TunnelNarrowerThanTheScansResolveGoesAndWiderStays) {
  {
    Volume v = pierced_slab(0.002);  // a tunnel one 1 mm voxel wide, samples 2 mm apart
    ASSERT_EQ(solid_topology(v).genus, 1);
    const HandleRemovalStats s = remove_handles(v, nullptr, {.evidence = evidence_rule_for(v)});
    EXPECT_EQ(s.after.genus, 0);
    ASSERT_EQ(s.applied.size(), 1u);
    EXPECT_EQ(s.applied[0].evidence.seen, s.applied[0].voxels);
    EXPECT_TRUE(s.kept.empty());
    EXPECT_EQ(*mesh_report(v).genus, 0);
  }
  for (const double spacing : {0.0, 0.0005}) {  // unknown, or samples finer than the tunnel
    Volume v = pierced_slab(spacing);
    const HandleRemovalStats s = remove_handles(v, nullptr, {.evidence = evidence_rule_for(v)});
    EXPECT_EQ(s.after.genus, 1) << spacing;
    EXPECT_TRUE(s.applied.empty());
    // The handle left is located, with its reason: its repairs are short
    // but cross SEEN voxels the rule holds.
    ASSERT_EQ(s.kept.size(), 1u);
    EXPECT_EQ(s.kept[0].reason, KeptReason::kForbidden);
    EXPECT_GT(s.kept[0].handle.cheaper().evidence.seen, 0);
    EXPECT_NEAR(s.kept[0].handle.position_m.x, 0.008, 0.0015);
    EXPECT_NEAR(s.kept[0].handle.position_m.y, 0.008, 0.0015);
    EXPECT_EQ(s.kept_unlocated, 0);
  }
  {  // a loop threshold below the tunnel's loop: kept for its length
    Volume v = pierced_slab(0.002);
    const HandleRemovalStats s = remove_handles(v, nullptr, {.max_loop_m = 0.001, .evidence = evidence_rule_for(v)});
    EXPECT_EQ(s.after.genus, 1);
    ASSERT_EQ(s.kept.size(), 1u);
    EXPECT_EQ(s.kept[0].reason, KeptReason::kLoopTooLong);
  }
  {  // a genus target reached first
    Volume v = pierced_slab(0.0);
    const HandleRemovalStats s = remove_handles(v, nullptr, {.genus_target = 1, .evidence = evidence_rule_for(v)});
    ASSERT_EQ(s.kept.size(), 1u);
    EXPECT_EQ(s.kept[0].reason, KeptReason::kTargetReached);
  }
}

TEST(EvidenceRuleFor, WidensTheAmbiguityToTheScansDisagreement) {
  Volume v({4, 4, 4}, 0.0001, {0, 0, 0});
  EXPECT_FLOAT_EQ(evidence_rule_for(v).ambiguous_seen_voxels, EvidenceRule{}.ambiguous_seen_voxels);
  EXPECT_EQ(evidence_rule_for(v).unresolved_loop_m, 0);
  v.set_evidence({.scan_disagreement_m = 0.0001, .scan_spacing_m = 0.0005});
  EXPECT_FLOAT_EQ(evidence_rule_for(v).ambiguous_seen_voxels, 1.0f);  // 0.1 mm at 0.1 mm voxels
  EXPECT_NEAR(evidence_rule_for(v).unresolved_loop_m, std::numbers::pi * 0.0005, 1e-12);
  Volume coarse({4, 4, 4}, 0.001, {0, 0, 0});
  coarse.set_evidence({.scan_disagreement_m = 0.0001});
  EXPECT_FLOAT_EQ(evidence_rule_for(coarse).ambiguous_seen_voxels, 0.25f);  // never below the default
}

TEST(HandleOptions, OutOfRangeThrowsInputError) {
  Volume v = scanned(shapes::Kind::kSphere, 0.2f);
  EXPECT_THROW(find_handles(v, nullptr, {.radius_voxels = 0}), InputError);
  EXPECT_THROW(find_handles(v, nullptr, {.radius_voxels = 65}), InputError);
  EXPECT_THROW(remove_handles(v, nullptr, {.max_loop_m = 0}), InputError);
  EXPECT_THROW(remove_handles(v, nullptr, {.genus_target = -1}), InputError);
  EXPECT_THROW(remove_handles(v, nullptr, {.min_piece_fraction = 2}), InputError);
  const Volume other({3, 3, 3}, 1.0, {0, 0, 0});
  EXPECT_THROW(find_handles(v, &other, {}), InputError);
}

}  // namespace
}  // namespace holefill::handles
