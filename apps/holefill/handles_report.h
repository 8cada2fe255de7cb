#pragma once
// The handle report and the handle removal as the CLI shows them (handles,
// reconstruct).
#include <nlohmann/json.hpp>
#include <string>

#include "handles/handles.h"

namespace holefill::cli {

// One repair site: repair, position_mm, box, voxels, loop_mm, loop_voxels,
// area_mm2, evidence {empty, unseen, seen}, allowed, genus_change.
nlohmann::json site_json(const handles::RepairSite& site);
// The report: before {components, cavities, genus}, handles [{position_mm,
// fill, cut, cheaper}], unlocated.
nlohmann::json handle_report_json(const handles::HandleReport& report);
// A table, one line per handle.
std::string handle_report_table(const handles::HandleReport& report);

nlohmann::json removal_json(const handles::HandleRemovalStats& stats, double voxel_m);
// One line: "handles: genus 6 -> 1 (removed 4 by fill, 1 by cut, 3 located), 12 specks (830 voxels) removed, ...".
std::string removal_summary(const handles::HandleRemovalStats& stats);
// One indented line per repair applied (at most 20, then a count).
std::string applied_repairs(const handles::HandleRemovalStats& stats);

}  // namespace holefill::cli
