#pragma once
// Internal to mesh/: the height grid of fair_vertices' grid solve (mesh.h)
// and the phases that work on the grid alone, each callable on a small
// hand-made grid. Not included from outside the module.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace holefill::mesh::detail {

// A region's heights over its plane, sampled on a square grid: cell (i, j)
// has its centre at plane coordinates (x0 + i, y0 + j), in cells, and is
// index j * width + i.
struct HeightGrid {
  enum : std::uint8_t { kOut = 0, kKnown = 1, kUnknown = 2 };
  double x0 = 0, y0 = 0;
  int width = 0, rows = 0;
  std::vector<std::uint8_t> cell;      // kOut (no triangle covers it), kKnown (observed) or kUnknown (the region's)
  std::vector<double> value;           // the height at the cell's centre (kOut: 0)
  std::vector<double> known_distance;  // |height| of the known triangle kept (the nearest to the plane)

  std::size_t at(int i, int j) const { return static_cast<std::size_t>(j) * width + i; }
};

// Cells no triangle covered between covered ones (under a sliver's
// shadow, between the centres of a steep step) become unknown: in two
// passes, an inner kOut cell with three or four covered face neighbours,
// one of them unknown, becomes kUnknown with the mean of its covered
// neighbours' values (those of the pass before). A gap in the domain would
// free the energy there and let a spike through.
void fill_gaps(HeightGrid& grid);

// The solve's variables: per cell its number, or -1 for a known cell
// within kRimCells of an unknown one (held exactly: the rim) and for cells
// outside the domain. Unknown cells and the other known cells (held to
// their heights by a soft weight) are numbered in cell order.
struct Variables {
  std::vector<std::int32_t> of_cell;
  std::int32_t count = 0;
};

// The variables, or nothing when there is nothing to solve (no unknown
// cell) or nothing to anchor it (no known cell).
std::optional<Variables> number_variables(const HeightGrid& grid);

// The heights that minimise the grid energy of `continuity` (1: the
// five-point Laplacian's square; 2: the square of its differences between
// neighbouring cells) over the variables, plus the soft data weight on the
// known variables and a tiny ridge toward the start on the unknown ones,
// written into grid.value. False (the grid's values then partly written)
// if the solve fails or an unknown cell moves by more than `max_change`
// (a run-away solution).
bool solve_heights(HeightGrid& grid, const Variables& variables, int continuity, double max_change);

}  // namespace holefill::mesh::detail
