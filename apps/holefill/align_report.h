#pragma once
// The alignment report (align.h) as JSON and as a one-line summary, shared by
// `align` and `reconstruct --align`.
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "align/align.h"

namespace holefill::cli {

// Every scan (with its file name where `files` has one), every pair, the
// overall residuals; with `refined`, the residuals after and each scan's
// change of pose too. Lengths in mm.
nlohmann::json align_json(const align::AlignResult& result, std::span<const std::string> files, bool refined);

// "align: 15 scans, 53 pairs, residual median 0.118 -> 0.082 mm, p90 0.330 -> 0.247 mm,
// largest move 1.32 mm / 0.49 deg, 0 isolated, 2.27 s"
std::string align_summary(const align::AlignResult& result);

}  // namespace holefill::cli
