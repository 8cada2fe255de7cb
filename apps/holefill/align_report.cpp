#include "align_report.h"

#include <algorithm>

#include <fmt/format.h>

namespace holefill::cli {
namespace {

nlohmann::json residuals_json(const align::Residuals& r) {
  return {{"matches", r.matches}, {"median_mm", r.median_m * 1e3}, {"p90_mm", r.p90_m * 1e3}};
}

}  // namespace

nlohmann::json align_json(const align::AlignResult& r, std::span<const std::string> files, bool refined) {
  nlohmann::json scans = nlohmann::json::array();
  for (std::size_t i = 0; i < r.scans.size(); ++i) {
    const align::ScanReport& s = r.scans[i];
    nlohmann::json j = {{"index", i}, {"samples", s.samples}, {"fixed", s.fixed}, {"isolated", s.isolated}};
    if (i < files.size()) j["file"] = files[i];
    if (refined) {
      j["moved_mm"] = s.moved_m * 1e3;
      j["rotated_deg"] = s.rotated_deg;
    }
    scans.push_back(j);
  }
  nlohmann::json pairs = nlohmann::json::array();
  for (const align::PairReport& p : r.pairs) {
    nlohmann::json j = {
        {"a", p.a}, {"b", p.b}, {"overlap", p.overlap}, {"edge", p.edge}, {"before", residuals_json(p.before)}};
    if (refined) j["after"] = residuals_json(p.after);
    pairs.push_back(j);
  }
  nlohmann::json out = {{"scans", scans},
                        {"pairs", pairs},
                        {"edges", r.edges},
                        {"parts", r.parts},
                        {"before", residuals_json(r.before)},
                        {"seconds", r.seconds}};
  if (refined) {
    out["after"] = residuals_json(r.after);
    out["iterations"] = r.iterations;
    out["kept_given"] = r.kept_given;
  }
  return out;
}

std::string align_summary(const align::AlignResult& r) {
  double moved = 0, rotated = 0;
  std::size_t isolated = 0;
  for (const align::ScanReport& s : r.scans) {
    moved = std::max(moved, s.moved_m);
    rotated = std::max(rotated, s.rotated_deg);
    isolated += s.isolated;
  }
  return fmt::format(
      "align: {} scans, {} pose-graph edges, residual median {:.3f} -> {:.3f} mm, p90 {:.3f} -> {:.3f} mm, "
      "largest change {:.3f} mm / {:.3f} deg, {} isolated, {:.2f} s{}",
      r.scans.size(), r.edges, r.before.median_m * 1e3, r.after.median_m * 1e3, r.before.p90_m * 1e3,
      r.after.p90_m * 1e3, moved * 1e3, rotated, isolated, r.seconds,
      r.kept_given ? " (the given poses kept: refining them lowered no residual)" : "");
}

}  // namespace holefill::cli
