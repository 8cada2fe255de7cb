// Volumetric diffusion (ops::diffuse): equal to a plain dense Gauss-Seidel
// iteration run to convergence, on random volumes; observed and carved
// voxels untouched; limited to its reach and its box; undone exactly; and,
// on a seen plane with a hole, it closes the hole in the open surface.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "extract/extract.h"
#include "mesh/mesh.h"
#include "ops/ops.h"
#include "volume/random_volume.h"

namespace holefill::ops {
namespace {

using volume::Element;
using volume::State;

// The reference: the same unknowns (a breadth-first search on the dense
// grid) and the same equations, solved by Gauss-Seidel sweeps until the
// largest change is below 1e-9 voxels.
std::vector<float> dense_reference(const volume::Volume& v, int reach, const Box& box) {
  const volume::DenseArrays a = volume::to_dense(v);
  const Dims d = v.dims();
  const auto at = [&](int x, int y, int z) { return x + std::int64_t{d.x} * (y + std::int64_t{d.y} * z); };
  const auto inside = [&](int x, int y, int z) {
    return x >= std::max(box.x0, 1) && x <= std::min(box.x1, d.x - 2) && y >= std::max(box.y0, 1) &&
           y <= std::min(box.y1, d.y - 2) && z >= std::max(box.z0, 1) && z <= std::min(box.z1, d.z - 2);
  };
  const int offsets[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
  std::vector<int> steps(static_cast<std::size_t>(d.count()), -1);
  for (std::int64_t k = 0; k < d.count(); ++k)
    if (a.states[static_cast<std::size_t>(k)] == 2) steps[static_cast<std::size_t>(k)] = 0;
  for (int s = 1; s <= reach; ++s)
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y)
        for (int x = 0; x < d.x; ++x) {
          const std::int64_t k = at(x, y, z);
          if (steps[static_cast<std::size_t>(k)] >= 0 || a.states[static_cast<std::size_t>(k)] != 1 || !inside(x, y, z))
            continue;
          for (const auto& o : offsets) {
            const int nx = x + o[0], ny = y + o[1], nz = z + o[2];
            if (nx < 0 || ny < 0 || nz < 0 || nx >= d.x || ny >= d.y || nz >= d.z) continue;
            const int n = steps[static_cast<std::size_t>(at(nx, ny, nz))];
            if (n == s - 1) {
              steps[static_cast<std::size_t>(k)] = s;
              break;
            }
          }
        }
  std::vector<float> value(a.distance_voxels.begin(), a.distance_voxels.end());
  for (std::int64_t k = 0; k < d.count(); ++k)
    if (steps[static_cast<std::size_t>(k)] > 0) value[static_cast<std::size_t>(k)] = 0;
  for (int iteration = 0; iteration < 200000; ++iteration) {
    double change = 0;
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y)
        for (int x = 0; x < d.x; ++x) {
          const std::int64_t k = at(x, y, z);
          if (steps[static_cast<std::size_t>(k)] <= 0) continue;
          double sum = 0;
          int degree = 0;
          for (const auto& o : offsets) {
            const int nx = x + o[0], ny = y + o[1], nz = z + o[2];
            if (nx < 0 || ny < 0 || nz < 0 || nx >= d.x || ny >= d.y || nz >= d.z) {
              sum += 1, ++degree;
              continue;
            }
            const auto n = static_cast<std::size_t>(at(nx, ny, nz));
            if (a.states[n] == 2)
              sum += a.distance_voxels[n], ++degree;
            else if (a.states[n] == 0)
              sum += 1, ++degree;
            else if (steps[n] > 0)
              sum += value[n], ++degree;
          }
          const double next = sum / degree;
          change = std::max(change, std::abs(next - value[static_cast<std::size_t>(k)]));
          value[static_cast<std::size_t>(k)] = static_cast<float>(next);
        }
    if (change < 1e-9) break;
  }
  for (std::int64_t k = 0; k < d.count(); ++k)
    if (steps[static_cast<std::size_t>(k)] < 0 && a.states[static_cast<std::size_t>(k)] != 2)
      value[static_cast<std::size_t>(k)] = std::nanf("");  // not an unknown
  return value;
}

TEST(Diffuse, EqualsADenseIterationToConvergence) {
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    volume::Volume v = test::random_volume({14, 12, 11}, seed);
    const volume::Volume before = v;
    const int reach = 1 + static_cast<int>(seed % 3);
    const Box box = seed % 2 ? Box::of(v.dims()) : Box{2, 10, 1, 9, 3, 8};
    const std::vector<float> want = dense_reference(before, reach, box);
    const DiffuseResult r = diffuse(v, {.reach = reach, .box = box, .tolerance = 1e-10});
    EXPECT_TRUE(r.converged);
    const volume::DenseArrays was = volume::to_dense(before), got = volume::to_dense(v);
    std::int64_t unknowns = 0;
    for (std::size_t k = 0; k < want.size(); ++k) {
      if (was.states[k] != 1 || std::isnan(want[k])) {
        // Everything else is as it was, bit for bit.
        EXPECT_EQ(got.states[k], was.states[k]) << "seed " << seed << " voxel " << k;
        EXPECT_EQ(got.distance_voxels[k], was.distance_voxels[k]);
        EXPECT_EQ(got.weight[k], was.weight[k]);
        continue;
      }
      ++unknowns;
      ASSERT_EQ(got.states[k], 2) << "seed " << seed << " voxel " << k;
      EXPECT_EQ(got.weight[k], 0.0f);
      EXPECT_NEAR(got.distance_voxels[k], want[k], 1.0 / 1024) << "seed " << seed << " voxel " << k;
    }
    EXPECT_EQ(r.voxels_changed, unknowns);
    EXPECT_GT(unknowns, 0) << "seed " << seed;
  }
}

TEST(Diffuse, UndoRestoresTheVolumeAndRecipesRunIt) {
  volume::Volume v = test::random_volume({16, 12, 10}, 7);
  const volume::Volume before = v;
  DiffuseResult r = diffuse(v, {.reach = 3, .keep_undo = true});
  ASSERT_GT(r.voxels_changed, 0);
  undo(v, std::move(r.undo));
  for (int z = 0; z < v.dims().z; ++z)
    for (int y = 0; y < v.dims().y; ++y) EXPECT_EQ(v.encoded_line(y, z), before.encoded_line(y, z));

  volume::Volume by_recipe = before, direct = before;
  const std::int64_t changed = apply_recipe(by_recipe, parse_recipe("diffuse:3"));
  EXPECT_EQ(changed, diffuse(direct, {.reach = 3}).voxels_changed);
  for (int z = 0; z < v.dims().z; ++z)
    for (int y = 0; y < v.dims().y; ++y) EXPECT_EQ(by_recipe.encoded_line(y, z), direct.encoded_line(y, z));

  EXPECT_EQ(format_recipe(parse_recipe("dilate:1,diffuse:8")), "dilate:1,diffuse:8");
  EXPECT_THROW(parse_recipe("diffuse:65"), InputError);
  EXPECT_THROW(sweep(v, Operator::kDiffuse), InputError);
  EXPECT_THROW(diffuse(v, {.reach = 0}), InputError);
  EXPECT_THROW(diffuse(v, {.reach = 3, .tolerance = 0}), InputError);
}

// A plane seen from above (SEEN within 2 voxels of z = 10.3, carved above),
// with a disc of radius 5 that returned nothing: UNSEEN through the band
// and above it. The open surface has a hole there; diffusion spreads the
// distance across and the hole closes, flat, at the plane's height.
TEST(Diffuse, ClosesAHoleInASeenPlane) {
  const Dims d{32, 32, 22};
  volume::Volume v(d, 0.001, {0, 0, 0}, Element::unseen());
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      for (int x = 0; x < d.x; ++x) {
        const float distance = static_cast<float>(z) - 10.3f;
        const bool hole = (x - 16) * (x - 16) + (y - 16) * (y - 16) < 25;
        Element& e = line[static_cast<std::size_t>(x)];
        if (hole)
          e = Element::unseen();
        else if (std::abs(distance) <= 2)
          e = Element::seen(distance, 1, {0, 0, 1});
        else
          e = distance > 0 ? Element::empty() : Element::unseen();
      }
      v.write_line(y, z, line);
    }
  const auto hole_loops = [](const volume::Volume& vol) {
    return mesh::topology_report(extract::extract_mesh(vol, {.fill = extract::Fill::kNone})).boundary_loops;
  };
  EXPECT_EQ(hole_loops(v), 2u);  // the plane's outer edge and the hole
  const DiffuseResult r = diffuse(v, {.reach = 6});
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(hole_loops(v), 1u);
  const Mesh m = extract::extract_mesh(v, {.fill = extract::Fill::kNone});
  for (const Vec3f& p : m.positions) {
    if (std::hypot(p.x * 1000 - 16, p.y * 1000 - 16) < 4) {
      EXPECT_NEAR(p.z * 1000, 10.3, 0.2);
    }
  }
}

}  // namespace
}  // namespace holefill::ops
