// load_scans: a .conf and its scans, read and triangulated in parallel.
#include <algorithm>
#include <system_error>

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "scan/scan.h"

namespace holefill::scan {

std::vector<AlignedScan> load_scans(const std::filesystem::path& conf, const TriangulateOptions& opts,
                                    const ProgressFn& progress) {
  const std::vector<ConfEntry> entries = read_conf(conf);
  const std::string conf_name = conf.filename().string();
  if (entries.empty())
    throw InputError(
        fmt::format("{}: names no scans (a scan is a line 'bmesh FILE tx ty tz qx qy qz qw')", conf.string()));
  // Checked up front, in .conf order, so the first missing file is the one
  // reported, with its line, before any parallel work starts.
  for (const ConfEntry& entry : entries) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(entry.file, ec))
      throw InputError(fmt::format("{}:{}: scan file '{}' not found", conf_name, entry.line, entry.file.string()));
  }
  std::vector<AlignedScan> scans(entries.size());
  // Batches as wide as the thread pool: progress is reported between them
  // from this thread only, as ProgressFn promises.
  const std::size_t batch = static_cast<std::size_t>(std::max(1, tbb::this_task_arena::max_concurrency()));
  if (progress) progress("load scans", 0.0);
  for (std::size_t begin = 0; begin < entries.size(); begin += batch) {
    const std::size_t end = std::min(entries.size(), begin + batch);
    tbb::parallel_for(begin, end, [&](std::size_t i) {
      AlignedScan& s = scans[i];
      s.scan = read_range_scan(entries[i].file);
      s.to_world = entries[i].to_world;
      s.mesh = triangulate(s.scan, opts);
    });
    if (progress) progress("load scans", static_cast<double>(end) / entries.size());
  }
  std::size_t points = 0;
  for (const AlignedScan& s : scans) points += s.scan.points.size();
  if (points == 0) {
    std::string files;
    for (std::size_t i = 0; i < entries.size() && i < 3; ++i)
      files += (i ? ", " : "") + entries[i].file.filename().string();
    if (entries.size() > 3) files += ", ...";
    throw InputError(fmt::format("{}: no scan it names holds any points ({} scan{}: {})", conf.string(), entries.size(),
                                 entries.size() == 1 ? "" : "s", files));
  }
  return scans;
}

}  // namespace holefill::scan
