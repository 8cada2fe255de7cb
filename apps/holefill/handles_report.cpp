#include "handles_report.h"

#include <fmt/format.h>

namespace holefill::cli {
namespace {

nlohmann::json topology_json(const handles::SolidTopology& t) {
  return {{"components", t.components}, {"cavities", t.cavities}, {"genus", t.genus}};
}

const char* repair_name(handles::Repair r) { return r == handles::Repair::kFill ? "fill" : "cut"; }

std::string evidence_text(const handles::EvidenceCounts& e) {
  return fmt::format("{} SEEN, {} UNSEEN, {} EMPTY", e.seen, e.unseen, e.empty);
}

}  // namespace

nlohmann::json site_json(const handles::RepairSite& s) {
  return {{"repair", repair_name(s.repair)},
          {"position_mm", {s.position_m.x * 1e3, s.position_m.y * 1e3, s.position_m.z * 1e3}},
          {"box", {s.box.x0, s.box.x1, s.box.y0, s.box.y1, s.box.z0, s.box.z1}},
          {"voxels", s.voxels},
          {"loop_mm", s.loop_m * 1e3},
          {"loop_voxels", s.loop_voxels},
          {"area_mm2", s.area_m2 * 1e6},
          {"evidence", {{"empty", s.evidence.empty}, {"unseen", s.evidence.unseen}, {"seen", s.evidence.seen}}},
          {"allowed", s.allowed},
          {"genus_change", s.genus_change}};
}

nlohmann::json handle_json(const handles::Handle& h) {
  nlohmann::json e;
  e["position_mm"] = {h.position_m.x * 1e3, h.position_m.y * 1e3, h.position_m.z * 1e3};
  e["fill"] = h.fill ? site_json(*h.fill) : nlohmann::json(nullptr);
  e["cut"] = h.cut ? site_json(*h.cut) : nlohmann::json(nullptr);
  e["cheaper"] = repair_name(h.cheaper().repair);
  return e;
}

nlohmann::json handle_report_json(const handles::HandleReport& report) {
  nlohmann::json j;
  j["before"] = topology_json(report.before);
  j["voxel_m"] = report.voxel_size_m;
  j["handles"] = nlohmann::json::array();
  for (const handles::Handle& h : report.handles) j["handles"].push_back(handle_json(h));
  j["unlocated"] = report.unlocated;
  return j;
}

std::string handle_report_table(const handles::HandleReport& report) {
  std::string out = fmt::format(
      "genus {} in {} piece(s), {} cavity(ies); {} handle(s) located, {} larger than the search\n", report.before.genus,
      report.before.components, report.before.cavities, report.handles.size(), report.unlocated);
  out += fmt::format("{:>3}  {:>26}  {:>18}  {:>18}  {:>5}  {}\n", "#", "position (mm)", "tunnel loop (fill)",
                     "handle loop (cut)", "best", "evidence of the cheaper repair");
  auto loop = [](const std::optional<handles::RepairSite>& s) {
    return s ? fmt::format("{:.2f} mm / {} vox", s->loop_m * 1e3, s->loop_voxels) : std::string("-");
  };
  for (std::size_t k = 0; k < report.handles.size(); ++k) {
    const handles::Handle& h = report.handles[k];
    const handles::RepairSite& best = h.cheaper();
    out += fmt::format("{:>3}  {:>8.2f} {:>8.2f} {:>8.2f}  {:>18}  {:>18}  {:>5}  {}{}\n", k + 1, h.position_m.x * 1e3,
                       h.position_m.y * 1e3, h.position_m.z * 1e3, loop(h.fill), loop(h.cut), repair_name(best.repair),
                       evidence_text(best.evidence), best.allowed ? "" : " (evidence forbids)");
  }
  return out;
}

nlohmann::json removal_json(const handles::HandleRemovalStats& s, double voxel_m) {
  nlohmann::json j;
  j["before"] = topology_json(s.before);
  j["after"] = topology_json(s.after);
  j["candidate_sites"] = s.candidate_sites;
  j["removed_by_fill"] = s.removed_by_fill;
  j["removed_by_cut"] = s.removed_by_cut;
  j["flipped_voxels"] = s.flipped_voxels;
  j["specks_removed"] = s.specks_removed;
  j["speck_voxels"] = s.speck_voxels;
  j["cavities_filled"] = s.cavities_filled;
  j["cavity_voxels"] = s.cavity_voxels;
  j["voxel_m"] = voxel_m;
  j["applied"] = nlohmann::json::array();
  for (const auto& site : s.applied) j["applied"].push_back(site_json(site));
  j["kept"] = nlohmann::json::array();
  for (const handles::KeptHandle& k : s.kept) {
    nlohmann::json e = handle_json(k.handle);
    e["reason"] = std::string(handles::name(k.reason));
    j["kept"].push_back(e);
  }
  j["kept_unlocated"] = s.kept_unlocated;
  j["explained"] = s.after.genus == 0 || !s.kept.empty() || s.kept_unlocated > 0;
  return j;
}

std::string removal_summary(const handles::HandleRemovalStats& s) {
  return fmt::format(
      "handles: genus {} -> {} (removed {} by fill, {} by cut, {} flipped voxels); {} speck(s) ({} voxels) "
      "removed, {} cavity(ies) filled; {} piece(s) left",
      s.before.genus, s.after.genus, s.removed_by_fill, s.removed_by_cut, s.flipped_voxels, s.specks_removed,
      s.speck_voxels, s.cavities_filled, s.after.components);
}

std::string applied_repairs(const handles::HandleRemovalStats& s) {
  std::string out;
  constexpr std::size_t kMaxLines = 20;
  for (std::size_t k = 0; k < s.applied.size() && k < kMaxLines; ++k) {
    const handles::RepairSite& r = s.applied[k];
    out += fmt::format("  removed by {} at ({:.2f}, {:.2f}, {:.2f}) mm: loop {:.2f} mm, {} voxels ({})\n",
                       repair_name(r.repair), r.position_m.x * 1e3, r.position_m.y * 1e3, r.position_m.z * 1e3,
                       r.loop_m * 1e3, r.voxels, evidence_text(r.evidence));
  }
  if (s.applied.size() > kMaxLines) out += fmt::format("  ... and {} more\n", s.applied.size() - kMaxLines);
  for (const handles::KeptHandle& k : s.kept) {
    const handles::RepairSite& r = k.handle.cheaper();
    out += fmt::format("  kept at ({:.2f}, {:.2f}, {:.2f}) mm: {}; cheaper repair {}, loop {:.2f} mm, {} voxels ({})\n",
                       k.handle.position_m.x * 1e3, k.handle.position_m.y * 1e3, k.handle.position_m.z * 1e3,
                       handles::name(k.reason), repair_name(r.repair), r.loop_m * 1e3, r.voxels,
                       evidence_text(r.evidence));
  }
  if (s.kept_unlocated > 0)
    out += fmt::format("  kept {} handle(s) wider than the search, not located\n", s.kept_unlocated);
  const auto explained = static_cast<std::int64_t>(s.kept.size()) + s.kept_unlocated;
  if (s.after.genus > 0 && explained == 0)
    out += fmt::format("  kept {} handle(s); --explain-handles says where and why\n", s.after.genus);
  return out;
}

}  // namespace holefill::cli
