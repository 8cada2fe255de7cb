#pragma once
// The topology report as the CLI shows it, shared by every command that
// prints one (stats, fill-fan, extract, reconstruct).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mesh/mesh.h"

namespace holefill::cli {

// One JSON object: every field of the report in snake_case (vertices,
// isolated_vertices, edges, faces, components, boundary_loops,
// boundary_edges, nonmanifold_edges, nonmanifold_vertices, degenerate_faces,
// duplicate_faces, euler, manifold, closed, genus, largest_component_genus,
// largest_component_faces, split_vertices); genus and largest_component_genus
// are null when the mesh has non-manifold edges (see mesh::TopologyReport).
nlohmann::json report_json(const mesh::TopologyReport& report);

// A short table, one "Label   value" line per field, values aligned, ending
// in a newline. Genus reads "n/a (non-manifold edges)" when there is none,
// and names the pinched vertices split to count it.
std::string report_table(const mesh::TopologyReport& report);

// Prints the report to stdout: report_json (indented) if `json`, else the table.
void print_report(const mesh::TopologyReport& report, bool json);

// One stage of a run for --profile: its seconds and the work it did
// (`work` counted in `unit`, e.g. 1.2e8 "voxels").
struct StageProfile {
  std::string stage;
  double seconds = 0;
  double work = 0;
  std::string unit;
};

// A table of the stages: seconds, share of their sum, work and work per
// second ("merge  2.10 s  23.4 %  1.6e+08 voxels  7.4e+07 voxels/s"),
// then the sum; ends in a newline.
std::string profile_table(const std::vector<StageProfile>& stages);

}  // namespace holefill::cli
