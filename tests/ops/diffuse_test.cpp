// Volumetric diffusion (ops::diffuse): equal to a plain dense Gauss-Seidel
// iteration run to convergence, on random volumes; observed and carved
// voxels untouched; limited to its reach and its box; undone exactly; and,
// on a seen plane with a hole, it closes the hole in the open surface.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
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

// The reference for normal-guided diffusion, written out plainly on the
// dense grid: the same unknowns; each takes the mean of the normals of its
// face neighbours from earlier steps (SEEN ones at step 0); every link to a
// face or edge neighbour conducts kappa / |o|^2, kappa = 1 - (1 - c) (n.u)^2
// with n the mean of both ends' normals (the unknown's alone towards EMPTY
// or beyond the grid) or, with no normal, 1 for faces and 0 for edges; then
// Gauss-Seidel sweeps to a change below 1e-9.
std::vector<float> dense_normal_reference(const volume::Volume& v, int reach, const Box& box, float c) {
  const volume::DenseArrays a = volume::to_dense(v);
  const Dims d = v.dims();
  const auto at = [&](int x, int y, int z) {
    return static_cast<std::size_t>(x + std::int64_t{d.x} * (y + std::int64_t{d.y} * z));
  };
  const auto in_grid = [&](int x, int y, int z) { return x >= 0 && y >= 0 && z >= 0 && x < d.x && y < d.y && z < d.z; };
  const auto in_box = [&](int x, int y, int z) {
    return x >= std::max(box.x0, 1) && x <= std::min(box.x1, d.x - 2) && y >= std::max(box.y0, 1) &&
           y <= std::min(box.y1, d.y - 2) && z >= std::max(box.z0, 1) && z <= std::min(box.z1, d.z - 2);
  };
  std::vector<std::array<int, 3>> faces, links;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int length2 = dx * dx + dy * dy + dz * dz;
        if (length2 == 1) faces.push_back({dx, dy, dz});
        if (length2 == 1 || length2 == 2) links.push_back({dx, dy, dz});
      }
  std::vector<Vec3f> normal(static_cast<std::size_t>(d.count()));
  std::vector<int> steps(static_cast<std::size_t>(d.count()), -1);
  for (std::size_t k = 0; k < steps.size(); ++k)
    if (a.states[k] == 2) {
      steps[k] = 0;
      normal[k] = normalized({a.normals[3 * k], a.normals[3 * k + 1], a.normals[3 * k + 2]});
    }
  for (int s = 1; s <= reach; ++s) {
    std::vector<std::size_t> now;
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y)
        for (int x = 0; x < d.x; ++x) {
          if (steps[at(x, y, z)] >= 0 || a.states[at(x, y, z)] != 1 || !in_box(x, y, z)) continue;
          for (const auto& o : faces)
            if (in_grid(x + o[0], y + o[1], z + o[2]) && steps[at(x + o[0], y + o[1], z + o[2])] == s - 1) {
              now.push_back(at(x, y, z));
              break;
            }
        }
    for (const std::size_t k : now) steps[k] = s;
    for (const std::size_t k : now) {
      const int x = static_cast<int>(k % static_cast<std::size_t>(d.x));
      const int y = static_cast<int>(k / static_cast<std::size_t>(d.x) % static_cast<std::size_t>(d.y));
      const int z = static_cast<int>(k / (static_cast<std::size_t>(d.x) * static_cast<std::size_t>(d.y)));
      Vec3f sum{};
      for (const auto& o : faces) {
        if (!in_grid(x + o[0], y + o[1], z + o[2])) continue;
        const std::size_t n = at(x + o[0], y + o[1], z + o[2]);
        if (steps[n] >= 0 && steps[n] < s) sum += normal[n];
      }
      normal[k] = normalized(sum);
    }
  }
  const auto kappa = [&](const std::array<int, 3>& o, Vec3f n) {
    const double length2 = o[0] * o[0] + o[1] * o[1] + o[2] * o[2];
    if (norm(n) == 0) return length2 == 1 ? 1.0 : 0.0;
    const double along = (n.x * o[0] + n.y * o[1] + n.z * o[2]) / std::sqrt(length2);
    return (1 - (1 - c) * along * along) / length2;
  };
  std::vector<double> value(a.distance_voxels.begin(), a.distance_voxels.end());
  for (std::size_t k = 0; k < value.size(); ++k)
    if (steps[k] > 0) value[k] = 0;
  for (int iteration = 0; iteration < 200000; ++iteration) {
    double change = 0;
    for (int z = 0; z < d.z; ++z)
      for (int y = 0; y < d.y; ++y)
        for (int x = 0; x < d.x; ++x) {
          const std::size_t k = at(x, y, z);
          if (steps[k] <= 0) continue;
          double sum = 0, total = 0;
          for (const auto& o : links) {
            const int nx = x + o[0], ny = y + o[1], nz = z + o[2];
            if (!in_grid(nx, ny, nz)) {
              const double w = kappa(o, normal[k]);
              sum += w, total += w;
              continue;
            }
            const std::size_t n = at(nx, ny, nz);
            if (a.states[n] == 1 && steps[n] <= 0) continue;  // no flux
            const double w = kappa(o, a.states[n] == 0 ? normal[k] : normalized(normal[k] + normal[n]));
            sum += w * (a.states[n] == 0 ? 1.0 : value[n]);
            total += w;
          }
          const double next = sum / total;
          change = std::max(change, std::abs(next - value[k]));
          value[k] = next;
        }
    if (change < 1e-9) break;
  }
  std::vector<float> out(value.size(), std::nanf(""));
  for (std::size_t k = 0; k < value.size(); ++k)
    if (steps[k] > 0) out[k] = static_cast<float>(value[k]);
  return out;
}

TEST(DiffuseNormal, EqualsADenseIterationToConvergence) {
  for (std::uint32_t seed = 11; seed <= 14; ++seed) {
    volume::Volume v = test::random_volume({14, 12, 11}, seed);
    const volume::Volume before = v;
    const int reach = 1 + static_cast<int>(seed % 3);
    const Box box = seed % 2 ? Box::of(v.dims()) : Box{2, 10, 1, 9, 3, 8};
    const float c = seed % 2 ? 0.1f : 0.5f;
    const std::vector<float> want = dense_normal_reference(before, reach, box, c);
    const DiffuseResult r =
        diffuse(v, {.reach = reach, .box = box, .tolerance = 1e-10, .normal_guided = true, .normal_conductance = c});
    EXPECT_TRUE(r.converged);
    const volume::DenseArrays was = volume::to_dense(before), got = volume::to_dense(v);
    std::int64_t unknowns = 0, with_normal = 0;
    for (std::size_t k = 0; k < want.size(); ++k) {
      if (std::isnan(want[k])) {
        EXPECT_EQ(got.states[k], was.states[k]) << "seed " << seed << " voxel " << k;
        EXPECT_EQ(got.distance_voxels[k], was.distance_voxels[k]);
        EXPECT_EQ(got.weight[k], was.weight[k]);
        continue;
      }
      ++unknowns;
      with_normal += got.normals[3 * k] != 0 || got.normals[3 * k + 1] != 0 || got.normals[3 * k + 2] != 0;
      ASSERT_EQ(got.states[k], 2) << "seed " << seed << " voxel " << k;
      EXPECT_EQ(got.weight[k], 0.0f);
      EXPECT_NEAR(got.distance_voxels[k], want[k], 1.0 / 1024) << "seed " << seed << " voxel " << k;
    }
    EXPECT_EQ(r.voxels_changed, unknowns);
    EXPECT_GT(unknowns, 0) << "seed " << seed;
    EXPECT_GT(with_normal, unknowns / 2) << "seed " << seed;  // the normals did reach in: the test tests them
  }
}

TEST(DiffuseNormal, WithoutNormalsIsPlainDiffusionToTheBit) {
  for (std::uint32_t seed = 21; seed <= 23; ++seed) {
    volume::Volume v = test::random_volume({16, 13, 12}, seed);
    std::vector<Element> line(static_cast<std::size_t>(v.dims().x));
    for (int z = 0; z < v.dims().z; ++z)
      for (int y = 0; y < v.dims().y; ++y) {
        v.read_line(y, z, line);
        for (Element& e : line) e.normal_q = {0, 0, 0};
        v.write_line(y, z, line);
      }
    volume::Volume plain = v, guided = v;
    const DiffuseResult a = diffuse(plain, {.reach = 3});
    const DiffuseResult b = diffuse(guided, {.reach = 3, .normal_guided = true});
    ASSERT_GT(a.voxels_changed, 0);
    EXPECT_EQ(a.iterations, b.iterations);
    for (int z = 0; z < v.dims().z; ++z)
      for (int y = 0; y < v.dims().y; ++y)
        EXPECT_EQ(plain.encoded_line(y, z), guided.encoded_line(y, z)) << "seed " << seed << " line " << y << "," << z;
  }
}

TEST(DiffuseNormal, RecipesRunItAndOptionsAreChecked) {
  const volume::Volume before = test::random_volume({16, 12, 10}, 7);
  volume::Volume by_recipe = before, direct = before;
  const std::int64_t changed = apply_recipe(by_recipe, parse_recipe("diffuse-normal:3"));
  EXPECT_EQ(changed, diffuse(direct, {.reach = 3, .normal_guided = true}).voxels_changed);
  for (int z = 0; z < before.dims().z; ++z)
    for (int y = 0; y < before.dims().y; ++y) EXPECT_EQ(by_recipe.encoded_line(y, z), direct.encoded_line(y, z));
  EXPECT_EQ(format_recipe(parse_recipe("diffuse-normal:8,diffuse:2")), "diffuse-normal:8,diffuse:2");
  EXPECT_THROW(parse_recipe("diffuse-normal:65"), InputError);
  volume::Volume v = before;
  EXPECT_THROW(sweep(v, Operator::kDiffuseNormal), InputError);
  EXPECT_THROW(diffuse(v, {.normal_guided = true, .normal_conductance = 0}), InputError);
  EXPECT_THROW(diffuse(v, {.normal_guided = true, .normal_conductance = 1.5f}), InputError);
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
