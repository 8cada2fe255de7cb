#pragma once
// Internal to holefill::ops: the phases of ops::diffuse (ops.h), each
// callable on a small hand-made region. Not included from outside the
// module.
#include <Eigen/Sparse>
#include <array>
#include <cstdint>
#include <vector>

#include "core/core.h"
#include "volume/volume.h"

namespace holefill::ops::detail {

// The box grown by one voxel (its neighbours), clipped to the grid, held
// dense (x fastest): states and distances.
struct Region {
  Box box;  // the grown box
  int nx = 0, ny = 0, nz = 0;
  std::vector<volume::State> states;
  std::vector<float> distance;
  std::vector<Vec3f> normal;  // unit or zero (none); read only for normal-guided diffusion

  std::int64_t index(int x, int y, int z) const {
    return (x - box.x0) + std::int64_t{nx} * ((y - box.y0) + std::int64_t{ny} * (z - box.z0));
  }
  // The voxel at index k.
  std::array<int, 3> coordinates(std::int64_t k) const {
    const int x = static_cast<int>(k % nx) + box.x0;
    const std::int64_t rest = k / nx;
    return {x, static_cast<int>(rest % ny) + box.y0, static_cast<int>(rest / ny) + box.z0};
  }
};

// The unknowns: the UNSEEN voxels of `box` (within region.box) within
// `reach` face steps of a SEEN voxel of the region, through UNSEEN voxels
// of `box`, as region indices in ascending (scan) order, so that the
// result does not depend on the search. With `guided`, each voxel found at
// step s also takes into region.normal the normalised sum of the normals of
// its face neighbours from the steps before (SEEN voxels at step 0).
std::vector<std::int64_t> find_band(Region& region, const Box& box, int reach, bool guided);

// The discrete Laplace equation at every unknown (row and column i for
// band[i]): matrix * x = rhs. Each link from an unknown to a neighbour (its
// 6 faces; with `guided` also its 12 edges, weighted by the conductance of
// the link's normal) adds its conductance to the diagonal; a SEEN
// neighbour adds conductance times its distance to rhs, an EMPTY one or
// one beyond `grid` (outside, +1 voxel) the conductance, an unknown one
// -conductance to the matrix, and an UNSEEN one outside the band nothing
// (no flux). Single precision, rows in order.
struct BandSystem {
  Eigen::SparseMatrix<float, Eigen::RowMajor> matrix;
  Eigen::VectorXf rhs;
};
BandSystem band_system(const Region& region, const std::vector<std::int64_t>& band, Dims grid, bool guided,
                       float normal_conductance);

}  // namespace holefill::ops::detail
