// The grid phases of fair_vertices' height-field solve (mesh/detail/
// fair_grid.h) on small hand-made grids: gaps in the domain filled, the rim
// held, and the energy's minimum on a plane of known heights the plane.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "mesh/detail/fair_grid.h"

namespace holefill::mesh::detail {
namespace {

// A width x rows grid, every cell known at height f(i, j).
template <typename F>
HeightGrid known_grid(int width, int rows, F f) {
  HeightGrid g;
  g.width = width;
  g.rows = rows;
  g.cell.assign(static_cast<std::size_t>(width) * rows, HeightGrid::kKnown);
  g.value.assign(g.cell.size(), 0.0);
  g.known_distance.assign(g.cell.size(), 1e300);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < width; ++i) g.value[g.at(i, j)] = f(i, j);
  return g;
}

TEST(FairGrid, GapNextToAnUnknownCellBecomesUnknownAtItsNeighboursMean) {
  HeightGrid g = known_grid(5, 5, [](int i, int) { return 10.0 + i; });
  g.cell[g.at(2, 2)] = HeightGrid::kOut;
  g.value[g.at(2, 2)] = 0;
  g.cell[g.at(3, 2)] = HeightGrid::kUnknown;
  // A gap among known cells only stays out of the domain.
  g.cell[g.at(1, 1)] = HeightGrid::kOut;
  g.value[g.at(1, 1)] = 0;
  fill_gaps(g);
  EXPECT_EQ(g.cell[g.at(2, 2)], HeightGrid::kUnknown);
  EXPECT_DOUBLE_EQ(g.value[g.at(2, 2)], (11.0 + 13.0 + 12.0 + 12.0) / 4);
  EXPECT_EQ(g.cell[g.at(1, 1)], HeightGrid::kOut);
  EXPECT_EQ(g.value[g.at(1, 1)], 0.0);
}

// Cells known on a tilted plane, `band` of them round a 3 x 3 block of
// unknown ones at 0 (a flat lid far off the plane) at cells band..band + 2.
double plane(int i, int j) { return 3.0 + 0.5 * i - 0.25 * j; }

HeightGrid lid_on_plane(int band = 4) {
  HeightGrid g = known_grid(3 + 2 * band, 3 + 2 * band, plane);
  for (int j = band; j < band + 3; ++j)
    for (int i = band; i < band + 3; ++i) {
      g.cell[g.at(i, j)] = HeightGrid::kUnknown;
      g.value[g.at(i, j)] = 0;
    }
  return g;
}

TEST(FairGrid, RimCellsAreHeldAndTheOthersNumberedInOrder) {
  const HeightGrid g = lid_on_plane();
  const std::optional<Variables> v = number_variables(g);
  ASSERT_TRUE(v.has_value());
  // The rim: the 16 known cells of the 5 x 5 block round the unknown 3 x 3.
  EXPECT_EQ(v->count, 121 - 16);
  EXPECT_EQ(v->of_cell[g.at(3, 3)], -1);
  EXPECT_EQ(v->of_cell[g.at(7, 5)], -1);
  EXPECT_EQ(v->of_cell[g.at(0, 0)], 0);
  EXPECT_EQ(v->of_cell[g.at(1, 0)], 1);
  EXPECT_GE(v->of_cell[g.at(5, 5)], 0);
  EXPECT_GE(v->of_cell[g.at(2, 5)], 0);

  // Nothing to solve without an unknown cell, nothing to hold it without a
  // known one.
  EXPECT_FALSE(number_variables(known_grid(5, 5, plane)).has_value());
  HeightGrid unknown = known_grid(5, 5, plane);
  unknown.cell.assign(unknown.cell.size(), HeightGrid::kUnknown);
  EXPECT_FALSE(number_variables(unknown).has_value());
}

TEST(FairGrid, EnergyMinimumOverAPlaneIsThePlane) {
  // A plane has no Laplacian: the lid must come up onto it. The band is as
  // wide as fair_vertices makes it (4 * continuity + 4 cells); the known
  // cells' soft weight and the unknown ones' ridge leave a trace far below
  // the tolerance on the lid (and, continuity 1, everywhere).
  for (const int continuity : {1, 2}) {
    HeightGrid g = lid_on_plane(4 * continuity + 4);
    const std::optional<Variables> v = number_variables(g);
    ASSERT_TRUE(v.has_value());
    ASSERT_TRUE(solve_heights(g, *v, continuity, 1e9)) << "continuity " << continuity;
    for (int j = 0; j < g.rows; ++j)
      for (int i = 0; i < g.width; ++i)
        if (continuity == 1 || g.cell[g.at(i, j)] == HeightGrid::kUnknown) {
          EXPECT_NEAR(g.value[g.at(i, j)], plane(i, j), 1e-4)
              << "continuity " << continuity << " at " << i << ", " << j;
        }
  }
}

TEST(FairGrid, SolutionMovingFartherThanAllowedIsRefused) {
  // The lid rises from 0 to the plane, by 3.5 to 5 (at cell (6, 4)): a
  // limit below 5 refuses it.
  HeightGrid g = lid_on_plane();
  const std::optional<Variables> v = number_variables(g);
  ASSERT_TRUE(v.has_value());
  EXPECT_FALSE(solve_heights(g, *v, 1, 4.0));
  HeightGrid h = lid_on_plane();
  EXPECT_TRUE(solve_heights(h, *v, 1, 5.5));
}

}  // namespace
}  // namespace holefill::mesh::detail
