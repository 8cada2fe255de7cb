// extract::estimate_extract_memory against the mesh extract_mesh makes: on
// small random volumes (fixed seed) the counted crossed edges are the
// vertices, give or take the few cube-centre vertices of ambiguous cubes
// and SEEN voxels of distance exactly 0 (with Fill::kNone, an upper bound).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "extract/extract.h"
#include "volume/volume.h"

namespace holefill::extract {
namespace {

using volume::Element;

// Blocks of random states (and SEEN voxels of random distance), so that
// lines have several runs and neighbouring lines differ.
volume::Volume random_volume(std::uint32_t seed, Dims d) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> state(0, 2), length(1, 6);
  std::uniform_real_distribution<float> distance(-2.0f, 2.0f);
  volume::Volume v(d, 0.001, {0, 0, 0}, Element::empty());
  std::vector<Element> line(static_cast<std::size_t>(d.x));
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y) {
      for (int x = 0; x < d.x;) {
        const int s = state(rng);
        const Element e = s == 0 ? Element::empty() : s == 1 ? Element::unseen() : Element::seen(distance(rng), 1, {});
        for (int n = length(rng); n > 0 && x < d.x; --n, ++x) line[static_cast<std::size_t>(x)] = e;
      }
      v.write_line(y, z, line);
    }
  return v;
}

TEST(ExtractEstimate, CountsTheVerticesOfRandomVolumes) {
  for (std::uint32_t seed = 1; seed <= 6; ++seed)
    for (const Fill fill : {Fill::kVrip, Fill::kNone}) {
      const volume::Volume v = random_volume(seed, {23, 17, 11});
      const ExtractEstimate e = estimate_extract_memory(v, {.fill = fill, .threads = 1});
      const Mesh mesh = extract_mesh(v, {.fill = fill, .threads = 1});
      SCOPED_TRACE(testing::Message() << "seed " << seed << (fill == Fill::kVrip ? " vrip" : " none"));
      ASSERT_GT(mesh.vertex_count(), 0u);
      const double ratio = static_cast<double>(e.crossed_edges) / static_cast<double>(mesh.vertex_count());
      EXPECT_GT(ratio, 0.85);
      // Without the filler, a crossed edge whose cubes all touch a voxel of
      // no data makes a vertex that is dropped after: the count is then an
      // upper bound (on scattered random SEEN voxels about twice; on the
      // bunny within 0.1 %).
      EXPECT_LT(ratio, fill == Fill::kVrip ? 1.25 : 3.0);
      EXPECT_GE(e.faces, mesh.face_count() / 2);
      EXPECT_GT(e.bytes, 24 * mesh.vertex_count() + 12 * mesh.face_count());
    }
}

TEST(ExtractEstimate, AConstantVolumeHasOnlyItsBoxOrNothing) {
  const Dims d{40, 20, 10};
  const volume::Volume unseen(d, 0.001, {0, 0, 0}, Element::unseen());
  // Closed by the filler: one vertex per voxel face on the grid's box.
  EXPECT_EQ(estimate_extract_memory(unseen, {.fill = Fill::kVrip}).crossed_edges, 2u * (40 * 20 + 20 * 10 + 40 * 10));
  EXPECT_EQ(extract_mesh(unseen, {.fill = Fill::kVrip}).vertex_count(), 2u * (40 * 20 + 20 * 10 + 40 * 10));
  EXPECT_EQ(estimate_extract_memory(unseen, {.fill = Fill::kNone}).crossed_edges, 0u);
  const volume::Volume empty(d, 0.001, {0, 0, 0}, Element::empty());
  EXPECT_EQ(estimate_extract_memory(empty, {.fill = Fill::kVrip}).crossed_edges, 0u);
}

}  // namespace
}  // namespace holefill::extract
