#include "report.h"

#include <iostream>

#include <fmt/format.h>

#include <utility>
#include <vector>

namespace holefill::cli {

nlohmann::json report_json(const mesh::TopologyReport& r) {
  nlohmann::json j = nlohmann::json::object();
  mesh::write_report_fields(j, r);
  return j;
}

std::string report_table(const mesh::TopologyReport& r) {
  auto genus = [&](const std::optional<std::int64_t>& g) {
    if (!g) return std::string("n/a (non-manifold edges)");
    return r.split_vertices ? fmt::format("{} (pinched vertices split: {})", *g, r.split_vertices) : std::to_string(*g);
  };
  const std::vector<std::pair<const char*, std::string>> rows = {
      {"Vertices", std::to_string(r.vertices)},
      {"Isolated vertices", std::to_string(r.isolated_vertices)},
      {"Edges", std::to_string(r.edges)},
      {"Faces", std::to_string(r.faces)},
      {"Components", std::to_string(r.components)},
      {"Boundary loops", std::to_string(r.boundary_loops)},
      {"Boundary edges", std::to_string(r.boundary_edges)},
      {"Non-manifold edges", std::to_string(r.nonmanifold_edges)},
      {"Non-manifold vertices", std::to_string(r.nonmanifold_vertices)},
      {"Euler", std::to_string(r.euler)},
      {"Genus", genus(r.genus)},
      {"Largest component genus", genus(r.largest_component_genus)},
      {"Largest component faces", std::to_string(r.largest_component_faces)},
      {"Manifold", r.is_manifold ? "yes" : "no"},
      {"Closed", r.is_closed ? "yes" : "no"},
      {"Degenerate faces", std::to_string(r.degenerate_faces)},
      {"Duplicate faces", std::to_string(r.duplicate_faces)},
  };
  std::string out;
  for (const auto& [label, value] : rows) out += fmt::format("{:<25}{}\n", label, value);
  return out;
}

void print_report(const mesh::TopologyReport& report, bool json) {
  if (json)
    std::cout << report_json(report).dump(2) << "\n";
  else
    std::cout << report_table(report);
}

std::string profile_table(const std::vector<StageProfile>& stages) {
  double total = 0;
  for (const StageProfile& s : stages) total += s.seconds;
  std::string out =
      fmt::format("{:<10} {:>9} {:>7} {:>12}  {:<14} {:>12}\n", "stage", "seconds", "share", "work", "", "per second");
  for (const StageProfile& s : stages) {
    const std::string rate = s.seconds > 0 && s.work > 0 ? fmt::format("{:.3g}", s.work / s.seconds) : "-";
    out += fmt::format("{:<10} {:>9.3f} {:>6.1f}% {:>12.4g}  {:<14} {:>12}\n", s.stage, s.seconds,
                       total > 0 ? 100 * s.seconds / total : 0.0, s.work, s.unit, rate);
  }
  out += fmt::format("{:<10} {:>9.3f} {:>6.1f}%\n", "sum", total, 100.0);
  return out;
}

}  // namespace holefill::cli
