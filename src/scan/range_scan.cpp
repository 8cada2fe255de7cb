// Reading and writing Stanford range scan PLYs (vertex + range_grid).
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "io/io.h"
#include "scan/scan.h"

namespace holefill::scan {

namespace {

// Largest grid we accept from obj_info before comparing it with the
// range_grid element (which the PLY reader already bounded by file size).
constexpr std::int64_t kMaxGridCells = std::int64_t{1} << 31;

int grid_size(const io::PlyData& ply, std::string_view key, const std::string& name) {
  const std::optional<std::string> value = ply.obj_info_value(key);
  if (!value) throw InputError(fmt::format("{}: obj_info {} missing", name, key));
  std::string_view text = *value;
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r')) text.remove_suffix(1);
  int n = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
  if (ec != std::errc{} || ptr != text.data() + text.size() || n <= 0)
    throw InputError(fmt::format("{}: obj_info {}: '{}' is not a positive integer", name, key, text.substr(0, 40)));
  return n;
}

const io::PlyProperty& scalar(const io::PlyElement& element, std::string_view property, const std::string& name) {
  const io::PlyProperty* p = element.find(property);
  if (p == nullptr) throw InputError(fmt::format("{}: element {} has no property {}", name, element.name, property));
  if (p->is_list || p->values.size() != element.count)
    throw InputError(fmt::format("{}: element {}, property {}: not a scalar property", name, element.name, property));
  return *p;
}

const io::PlyProperty& index_list(const io::PlyElement& grid, const std::string& name) {
  for (std::string_view candidate : {"vertex_indices", "vertex_index"}) {
    const io::PlyProperty* p = grid.find(candidate);
    if (p != nullptr && p->is_list) return *p;
  }
  // Some writers name the list differently; accept the element's only list.
  const io::PlyProperty* only = nullptr;
  int lists = 0;
  for (const io::PlyProperty& p : grid.properties)
    if (p.is_list) {
      only = &p;
      ++lists;
    }
  if (lists == 1) return *only;
  throw InputError(fmt::format("{}: element range_grid has no list property vertex_indices", name));
}

}  // namespace

RangeScan read_range_scan(const std::filesystem::path& path) {
  const io::PlyData ply = io::read_ply(path);
  RangeScan scan;
  scan.name = path.filename().string();
  const std::string& name = scan.name;

  const io::PlyElement* vertex = ply.find("vertex");
  if (vertex == nullptr) throw InputError(fmt::format("{}: no element vertex", name));
  const io::PlyElement* grid = ply.find("range_grid");
  if (grid == nullptr) throw InputError(fmt::format("{}: no element range_grid", name));
  scan.cols = grid_size(ply, "num_cols", name);
  scan.rows = grid_size(ply, "num_rows", name);
  const std::int64_t cells = std::int64_t{scan.cols} * scan.rows;
  if (cells > kMaxGridCells || static_cast<std::uint64_t>(cells) != grid->count)
    throw InputError(fmt::format("{}: element range_grid has {} cells, but obj_info num_cols * num_rows = {} * {} = {}",
                                 name, grid->count, scan.cols, scan.rows, cells));

  const io::PlyProperty& xs = scalar(*vertex, "x", name);
  const io::PlyProperty& ys = scalar(*vertex, "y", name);
  const io::PlyProperty& zs = scalar(*vertex, "z", name);
  const std::size_t n = vertex->count;
  scan.points.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3f p{static_cast<float>(xs.values[i]), static_cast<float>(ys.values[i]), static_cast<float>(zs.values[i])};
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw InputError(fmt::format("{}: element vertex {}: coordinates not finite", name, i));
    scan.points[i] = p;
  }
  if (vertex->find("confidence") != nullptr) {
    const io::PlyProperty& cs = scalar(*vertex, "confidence", name);
    scan.confidence.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double c = cs.values[i];
      if (!std::isfinite(c))
        throw InputError(fmt::format("{}: element vertex {}, property confidence: not finite", name, i));
      scan.confidence[i] = static_cast<float>(c < 0 ? 0 : (c > 1 ? 1 : c));
    }
  }

  const io::PlyProperty& list = index_list(*grid, name);
  if (list.offsets.size() != grid->count + 1)
    throw InputError(fmt::format("{}: element range_grid: malformed index list", name));
  scan.grid.assign(static_cast<std::size_t>(cells), -1);
  // Each point belongs to one cell: triangulate() derives its per-point
  // confidence from the cell's position in the grid.
  std::vector<bool> used(n, false);
  for (std::size_t cell = 0; cell < grid->count; ++cell) {
    const std::uint64_t begin = list.offsets[cell], end = list.offsets[cell + 1];
    const auto where = [&] {
      return fmt::format("{}: range_grid row {}, col {}", name, cell / scan.cols, cell % scan.cols);
    };
    if (end == begin) continue;
    if (end - begin > 1)
      throw InputError(fmt::format("{}: {} vertex indices (at most 1 allowed)", where(), end - begin));
    const double index = list.values[begin];
    if (!(index >= 0) || index != std::floor(index))
      throw InputError(fmt::format("{}: vertex index {} is not a valid index", where(), index));
    if (index >= static_cast<double>(n))
      throw InputError(fmt::format("{}: vertex {} >= vertex count {}", where(), static_cast<std::uint64_t>(index), n));
    const auto i = static_cast<std::size_t>(index);
    if (used[i]) throw InputError(fmt::format("{}: vertex {} already belongs to another cell", where(), i));
    used[i] = true;
    scan.grid[cell] = static_cast<std::int32_t>(i);
  }
  return scan;
}

void write_range_scan(const RangeScan& scan, const std::filesystem::path& path, ScanFormat format) {
  const std::string name = path.filename().string();
  const std::size_t n = scan.points.size();
  if (scan.cols <= 0 || scan.rows <= 0 ||
      scan.grid.size() != static_cast<std::size_t>(scan.cols) * static_cast<std::size_t>(scan.rows))
    throw InputError(fmt::format("{}: grid of {} cells does not match {} cols * {} rows", name, scan.grid.size(),
                                 scan.cols, scan.rows));
  if (!scan.confidence.empty() && scan.confidence.size() != n)
    throw InputError(fmt::format("{}: {} confidences for {} points", name, scan.confidence.size(), n));
  if (n > static_cast<std::size_t>(INT32_MAX)) throw InputError(fmt::format("{}: too many points ({})", name, n));

  io::PlyData ply;
  ply.comments.push_back("written by holefill (virtual scanner / range scan)");
  ply.obj_info.push_back(fmt::format("num_cols {}", scan.cols));
  ply.obj_info.push_back(fmt::format("num_rows {}", scan.rows));

  io::PlyElement vertex;
  vertex.name = "vertex";
  vertex.count = n;
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    io::PlyProperty p;
    p.name = axes[a];
    p.type = io::PlyType::kFloat32;
    p.values.resize(n);
    for (std::size_t i = 0; i < n; ++i) p.values.set(i, scan.points[i][a]);
    vertex.properties.push_back(std::move(p));
  }
  if (!scan.confidence.empty()) {
    io::PlyProperty p;
    p.name = "confidence";
    p.type = io::PlyType::kFloat32;
    p.values.assign(scan.confidence.begin(), scan.confidence.end());
    vertex.properties.push_back(std::move(p));
  }
  ply.elements.push_back(std::move(vertex));

  io::PlyElement grid;
  grid.name = "range_grid";
  grid.count = scan.grid.size();
  io::PlyProperty list;
  list.name = "vertex_indices";
  list.type = io::PlyType::kInt32;
  list.is_list = true;
  list.count_type = io::PlyType::kUInt8;
  list.offsets.reserve(scan.grid.size() + 1);
  list.offsets.push_back(0);
  list.values.reserve(n);
  for (std::size_t cell = 0; cell < scan.grid.size(); ++cell) {
    const std::int32_t index = scan.grid[cell];
    if (index >= 0) {
      if (static_cast<std::size_t>(index) >= n)
        throw InputError(fmt::format("{}: range_grid row {}, col {}: vertex {} >= vertex count {}", name,
                                     cell / scan.cols, cell % scan.cols, index, n));
      list.values.push_back(index);
    } else if (index != -1) {
      throw InputError(fmt::format("{}: range_grid row {}, col {}: invalid index {}", name, cell / scan.cols,
                                   cell % scan.cols, index));
    }
    list.offsets.push_back(list.values.size());
  }
  grid.properties.push_back(std::move(list));
  ply.elements.push_back(std::move(grid));

  io::write_ply(ply, path, format == ScanFormat::kAscii ? io::PlyFormat::kAscii : io::PlyFormat::kBinaryLittleEndian);
}

}  // namespace holefill::scan
