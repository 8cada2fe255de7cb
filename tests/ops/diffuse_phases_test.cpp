// The phases of ops::diffuse (ops/detail/diffuse.h) on small hand-made
// regions: the band of unknowns stops at its reach, at EMPTY voxels and at
// the box, carries the rim's normals in; the Laplace system between two
// SEEN voxels is the chain's, with no flux into UNSEEN voxels outside the
// band.
#include <gtest/gtest.h>

#include <Eigen/SparseCholesky>
#include <cstdint>
#include <vector>

#include "ops/detail/diffuse.h"

namespace holefill::ops::detail {
namespace {

using volume::State;

// A region of nx x 3 x 3 voxels, all UNSEEN, with normals when `guided`.
Region unseen_region(int nx, bool guided) {
  Region r;
  r.box = {0, nx - 1, 0, 2, 0, 2};
  r.nx = nx;
  r.ny = 3;
  r.nz = 3;
  const auto count = static_cast<std::size_t>(nx) * 9;
  r.states.assign(count, State::kUnseen);
  r.distance.assign(count, 0.0f);
  if (guided) r.normal.assign(count, Vec3f{});
  return r;
}

std::vector<std::int64_t> line_voxels(const Region& r, int from, int to) {
  std::vector<std::int64_t> out;
  for (int x = from; x <= to; ++x) out.push_back(r.index(x, 1, 1));
  return out;
}

TEST(DiffusePhases, BandStopsAtTheReachAtEmptyVoxelsAndAtTheBox) {
  // A SEEN voxel at the line's end (0, 1, 1); the box is the line x = 1..5.
  Region r = unseen_region(7, false);
  r.states[static_cast<std::size_t>(r.index(0, 1, 1))] = State::kSeen;
  const Box box{1, 5, 1, 1, 1, 1};
  EXPECT_EQ(find_band(r, box, 2, false), line_voxels(r, 1, 2));
  EXPECT_EQ(find_band(r, box, 8, false), line_voxels(r, 1, 5));  // not x = 6, beyond the box
  r.states[static_cast<std::size_t>(r.index(3, 1, 1))] = State::kEmpty;
  EXPECT_EQ(find_band(r, box, 8, false), line_voxels(r, 1, 2));
}

TEST(DiffusePhases, GuidedBandCarriesTheRimsNormalIn) {
  Region r = unseen_region(7, true);
  const auto seen = static_cast<std::size_t>(r.index(0, 1, 1));
  r.states[seen] = State::kSeen;
  r.normal[seen] = {0, 0, 1};
  const std::vector<std::int64_t> band = find_band(r, Box{1, 5, 1, 1, 1, 1}, 3, true);
  ASSERT_EQ(band, line_voxels(r, 1, 3));
  for (const std::int64_t k : band) {
    const Vec3f n = r.normal[static_cast<std::size_t>(k)];
    EXPECT_FLOAT_EQ(n.x, 0);
    EXPECT_FLOAT_EQ(n.y, 0);
    EXPECT_FLOAT_EQ(n.z, 1);
  }
  // Beyond the reach nothing is carried.
  const Vec3f beyond = r.normal[static_cast<std::size_t>(r.index(4, 1, 1))];
  EXPECT_EQ(beyond.z, 0.0f);
}

TEST(DiffusePhases, SystemBetweenTwoSeenVoxelsIsTheChainsLaplacian) {
  // SEEN at x = 0 (distance -1) and x = 4 (+1), the unknowns x = 1..3 between;
  // their other neighbours are UNSEEN outside the band: no flux.
  Region r = unseen_region(5, false);
  r.states[static_cast<std::size_t>(r.index(0, 1, 1))] = State::kSeen;
  r.distance[static_cast<std::size_t>(r.index(0, 1, 1))] = -1;
  r.states[static_cast<std::size_t>(r.index(4, 1, 1))] = State::kSeen;
  r.distance[static_cast<std::size_t>(r.index(4, 1, 1))] = 1;
  const std::vector<std::int64_t> band = find_band(r, Box{1, 3, 1, 1, 1, 1}, 8, false);
  ASSERT_EQ(band, line_voxels(r, 1, 3));
  const BandSystem s = band_system(r, band, Dims{5, 3, 3}, false, 0.1f);
  const Eigen::MatrixXf m(s.matrix);
  Eigen::MatrixXf expected(3, 3);
  expected << 2, -1, 0, -1, 2, -1, 0, -1, 2;
  EXPECT_EQ(m, expected);
  EXPECT_EQ(s.rhs, Eigen::Vector3f(-1, 0, 1));
  const Eigen::Vector3f solved =
      Eigen::SimplicialLDLT<Eigen::SparseMatrix<float>>(Eigen::SparseMatrix<float>(s.matrix)).solve(s.rhs);
  EXPECT_NEAR(solved[0], -0.5f, 1e-6f);
  EXPECT_NEAR(solved[1], 0.0f, 1e-6f);
  EXPECT_NEAR(solved[2], 0.5f, 1e-6f);

  // An EMPTY neighbour holds +1 voxel (outside), as SEEN +1 did; a SEEN one
  // beside the line adds its distance and a link.
  r.states[static_cast<std::size_t>(r.index(4, 1, 1))] = State::kEmpty;
  EXPECT_EQ(band_system(r, band, Dims{5, 3, 3}, false, 0.1f).rhs, Eigen::Vector3f(-1, 0, 1));
  r.states[static_cast<std::size_t>(r.index(3, 1, 2))] = State::kSeen;
  r.distance[static_cast<std::size_t>(r.index(3, 1, 2))] = 0.25f;
  const BandSystem with_seen = band_system(r, band, Dims{5, 3, 3}, false, 0.1f);
  EXPECT_FLOAT_EQ(with_seen.rhs[2], 1.25f);
  EXPECT_FLOAT_EQ(Eigen::MatrixXf(with_seen.matrix)(2, 2), 3);
}

}  // namespace
}  // namespace holefill::ops::detail
