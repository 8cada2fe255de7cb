// The virtual scanner: orthographic range grids of a mesh by depth buffer.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <system_error>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "scan/scan.h"

namespace holefill::scan {

namespace {

constexpr std::int64_t kMaxCells = std::int64_t{64} << 20;

void validate(const Mesh& mesh, const SimOptions& opts) {
  if (mesh.positions.empty() || mesh.triangles.empty()) throw InputError("simulate: the mesh has no triangles");
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3f p = mesh.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw InputError(fmt::format("simulate: vertex {}: position not finite", i));
  }
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    for (uint32_t v : mesh.triangles[f])
      if (v >= mesh.positions.size())
        throw InputError(
            fmt::format("simulate: triangle {}: vertex {} >= vertex count {}", f, v, mesh.positions.size()));
  if (opts.views < 1 || opts.views > 1000)
    throw InputError(fmt::format("simulate: views {} not in [1, 1000]", opts.views));
  if (!(opts.spacing_m >= 0) || !std::isfinite(opts.spacing_m))
    throw InputError(fmt::format("simulate: spacing_m {} not >= 0", opts.spacing_m));
  if (!(opts.noise_sigma_m >= 0) || !std::isfinite(opts.noise_sigma_m))
    throw InputError(fmt::format("simulate: noise_sigma_m {} not >= 0", opts.noise_sigma_m));
  if (!(opts.misalign_translation_m >= 0) || !std::isfinite(opts.misalign_translation_m))
    throw InputError(fmt::format("simulate: misalign_translation_m {} not >= 0", opts.misalign_translation_m));
  if (!(opts.misalign_rotation_rad >= 0) || !std::isfinite(opts.misalign_rotation_rad))
    throw InputError(fmt::format("simulate: misalign_rotation_rad {} not >= 0", opts.misalign_rotation_rad));
  if (!(opts.max_incidence_deg > 0 && opts.max_incidence_deg <= 90))
    throw InputError(fmt::format("simulate: max_incidence_deg {} not in (0, 90]", opts.max_incidence_deg));
  if (opts.margin_cells < 0 || opts.margin_cells > 1000)
    throw InputError(fmt::format("simulate: margin_cells {} not in [0, 1000]", opts.margin_cells));
  if (opts.turntable_height_m && !std::isfinite(*opts.turntable_height_m))
    throw InputError(fmt::format("simulate: turntable_height_m {} is not finite", *opts.turntable_height_m));
  if (!(opts.elevation_deg >= -89 && opts.elevation_deg <= 89))
    throw InputError(fmt::format("simulate: elevation_deg {} not in [-89, 89]", opts.elevation_deg));
  for (const SimOptions::NoDataCap& cap : opts.no_data_caps) {
    if (!(norm(cap.direction) > 0) || !std::isfinite(norm(cap.direction)))
      throw InputError("simulate: a no-data cap's direction is zero or not finite");
    if (!(cap.half_angle_deg > 0 && cap.half_angle_deg <= 180))
      throw InputError(fmt::format("simulate: a no-data cap's half angle {} is not in (0, 180]", cap.half_angle_deg));
  }
}

// Unit directions from the object's centre towards each scanner.
std::vector<Vec3f> view_directions(int views, ViewLayout layout, bool has_table, float elevation_deg) {
  std::vector<Vec3f> dirs;
  if (layout == ViewLayout::kFibonacci) {
    const double golden = std::numbers::pi * (3 - std::sqrt(5.0));
    for (int i = 0; i < views; ++i) {
      const double y = 1 - (2.0 * i + 1) / views;
      const double r = std::sqrt(std::max(0.0, 1 - y * y));
      const double phi = golden * i;
      dirs.push_back(normalized(
          Vec3f{static_cast<float>(r * std::cos(phi)), static_cast<float>(y), static_cast<float>(r * std::sin(phi))}));
    }
    return dirs;
  }
  const int poles = views >= 4 ? (has_table ? 1 : 2) : 0;
  const int ring = views - poles;
  // At elevation 0 the ring's y is exactly 0: with a table, a horizontal
  // view must not come out looking up by round-off.
  const double e = elevation_deg * std::numbers::pi / 180;
  const float ring_y = elevation_deg == 0 ? 0.0f : static_cast<float>(std::sin(e));
  for (int i = 0; i < ring; ++i) {
    const double a = 2 * std::numbers::pi * i / ring;
    dirs.push_back(
        {static_cast<float>(std::sin(a) * std::cos(e)), ring_y, static_cast<float>(std::cos(a) * std::cos(e))});
  }
  if (poles >= 1) dirs.push_back({0, 1, 0});
  if (poles == 2) dirs.push_back({0, -1, 0});
  return dirs;
}

// A right-handed scan frame whose +z points at the scanner; x is kept
// horizontal (perpendicular to world y) unless the view looks along y.
RigidTransform view_frame(Vec3f dir, Vec3f center) {
  const Vec3f up = std::abs(dir.y) > 0.99f ? Vec3f{1, 0, 0} : Vec3f{0, 1, 0};
  const Vec3f x = normalized(cross(up, dir));
  const Vec3f y = cross(dir, x);
  return transform_from_axes(x, y, dir, center);
}

std::uint64_t mix(std::uint64_t x) {  // splitmix64: independent streams per view
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

struct ViewGrid {
  double x0 = 0, y0 = 0, spacing = 0;
  int cols = 0, rows = 0;
};

// Whether a hit at `world` falls in one of the no-data caps about `center`.
bool in_no_data_cap(Vec3f world, Vec3f center, const SimOptions& opts) {
  const Vec3f d = normalized(world - center);
  for (const SimOptions::NoDataCap& cap : opts.no_data_caps)
    if (dot(d, normalized(cap.direction)) >= std::cos(cap.half_angle_deg * std::numbers::pi / 180)) return true;
  return false;
}

// The turntable seen along one view's lines of sight. The line through
// sample (px, py) of the scan frame is the points (px, py, z), z growing
// toward the scanner; its world height is y(z) = y0 + px * dy_dx + py *
// dy_dy + z * dy_dz. A view looking down (dy_dz > 0) meets the table where
// y(z) falls below its top, and stays in it beyond: the depth buffer's hit
// (the largest z on the object) is the first thing the line meets iff
// y(z_hit) >= top. A horizontal view's lines are blocked or not as a whole,
// by the same test; a view looking up comes from under the table.
struct TableView {
  bool is_present = false;
  bool blocks_all = false;
  double top_y = 0, y0 = 0, dy_dx = 0, dy_dy = 0, dy_dz = 0;

  TableView(const RigidTransform& frame, Vec3f dir, const std::optional<double>& top) {
    if (!top) return;
    is_present = true;
    top_y = *top;
    blocks_all = dir.y < 0;
    y0 = frame.to_world({0, 0, 0}).y;
    dy_dx = frame.direction_to_world({1, 0, 0}).y;
    dy_dy = frame.direction_to_world({0, 1, 0}).y;
    dy_dz = dir.y;
  }
  bool hides(double px, double py, double z) const {
    return is_present && (blocks_all || y0 + px * dy_dx + py * dy_dy + z * dy_dz < top_y);
  }
};

RangeScan scan_view(const Mesh& mesh, const RigidTransform& frame, const ViewGrid& g, Vec3f center,
                    const TableView& table, const SimOptions& opts, std::mt19937_64& rng) {
  if (table.blocks_all) {
    RangeScan scan;
    scan.cols = g.cols;
    scan.rows = g.rows;
    scan.grid.assign(static_cast<std::size_t>(g.cols) * g.rows, -1);
    return scan;
  }
  std::vector<Vec3f> p(mesh.positions.size());
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = frame.to_scan(mesh.positions[i]);

  const std::size_t cells = static_cast<std::size_t>(g.cols) * g.rows;
  std::vector<float> depth(cells, -std::numeric_limits<float>::infinity());
  std::vector<std::int32_t> face(cells, -1);
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    const Vec3f a = p[t[0]], b = p[t[1]], c = p[t[2]];
    const double area = (double{b.x} - a.x) * (double{c.y} - a.y) - (double{b.y} - a.y) * (double{c.x} - a.x);
    // Edge-on triangles hide nothing their neighbours do not.
    if (area == 0) continue;
    const double minx = std::min({a.x, b.x, c.x}), maxx = std::max({a.x, b.x, c.x});
    const double miny = std::min({a.y, b.y, c.y}), maxy = std::max({a.y, b.y, c.y});
    const int c0 = std::max(0, static_cast<int>(std::ceil((minx - g.x0) / g.spacing)));
    const int c1 = std::min(g.cols - 1, static_cast<int>(std::floor((maxx - g.x0) / g.spacing)));
    const int r0 = std::max(0, static_cast<int>(std::ceil((miny - g.y0) / g.spacing)));
    const int r1 = std::min(g.rows - 1, static_cast<int>(std::floor((maxy - g.y0) / g.spacing)));
    const auto edge = [](Vec3f u, Vec3f v, double px, double py) {
      return (double{v.x} - u.x) * (py - u.y) - (double{v.y} - u.y) * (px - u.x);
    };
    for (int r = r0; r <= r1; ++r) {
      const double py = g.y0 + r * g.spacing;
      for (int col = c0; col <= c1; ++col) {
        const double px = g.x0 + col * g.spacing;
        const double w0 = edge(b, c, px, py) / area, w1 = edge(c, a, px, py) / area, w2 = edge(a, b, px, py) / area;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const auto z = static_cast<float>(w0 * a.z + w1 * b.z + w2 * c.z);
        const std::size_t cell = static_cast<std::size_t>(r) * g.cols + col;
        if (z > depth[cell]) {
          depth[cell] = z;
          face[cell] = static_cast<std::int32_t>(f);
        }
      }
    }
  }

  const float min_cos = static_cast<float>(std::cos(opts.max_incidence_deg * std::numbers::pi / 180));
  std::normal_distribution<float> noise(0.0f, opts.noise_sigma_m > 0 ? opts.noise_sigma_m : 1.0f);
  RangeScan scan;
  scan.cols = g.cols;
  scan.rows = g.rows;
  scan.grid.assign(cells, -1);
  for (std::size_t cell = 0; cell < cells; ++cell) {
    if (face[cell] < 0) continue;
    const auto& t = mesh.triangles[face[cell]];
    const Vec3f n = normalized(cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]));
    if (std::abs(n.z) < min_cos) continue;
    const int r = static_cast<int>(cell / g.cols), col = static_cast<int>(cell % g.cols);
    if (table.hides(g.x0 + col * g.spacing, g.y0 + r * g.spacing, depth[cell])) continue;
    const Vec3f hit{static_cast<float>(g.x0 + col * g.spacing), static_cast<float>(g.y0 + r * g.spacing), depth[cell]};
    if (!opts.no_data_caps.empty() && in_no_data_cap(frame.to_world(hit), center, opts)) continue;
    float z = depth[cell];
    if (opts.noise_sigma_m > 0) z += noise(rng);
    scan.grid[cell] = static_cast<std::int32_t>(scan.points.size());
    scan.points.push_back({static_cast<float>(g.x0 + col * g.spacing), static_cast<float>(g.y0 + r * g.spacing), z});
  }
  return scan;
}

}  // namespace

RigidTransform random_motion(Vec3f center, float translation_m, float rotation_rad, std::mt19937_64& rng) {
  std::normal_distribution<float> unit(0.0f, 1.0f);
  Vec3f axis{};
  while (norm(axis) < 1e-3f) axis = {unit(rng), unit(rng), unit(rng)};
  axis = normalized(axis);
  const float angle = rotation_rad * unit(rng);
  const Vec3f dt = Vec3f{unit(rng), unit(rng), unit(rng)} * translation_m;
  RigidTransform m;
  const float s = std::sin(angle / 2);
  m.q = {axis.x * s, axis.y * s, axis.z * s, std::cos(angle / 2)};
  m.t = center - m.direction_to_world(center) + dt;
  return m;
}

std::vector<SimulatedScan> simulate(const Mesh& mesh, const SimOptions& opts) {
  validate(mesh, opts);
  const auto [lo, hi] = bounding_box(mesh.positions);
  const Vec3f center = (lo + hi) * 0.5f;
  const float diagonal = norm(hi - lo);
  const double spacing = opts.spacing_m > 0 ? opts.spacing_m : diagonal / 200.0;
  if (!(spacing > 0)) throw InputError("simulate: the mesh is a single point");

  const std::optional<double> table_top =
      opts.turntable_height_m ? std::optional<double>(double{lo.y} + *opts.turntable_height_m) : std::nullopt;
  const std::vector<Vec3f> dirs =
      view_directions(opts.views, opts.layout, opts.turntable_height_m.has_value(), opts.elevation_deg);
  std::vector<SimulatedScan> out(dirs.size());
  std::vector<ViewGrid> grids(dirs.size());
  for (std::size_t v = 0; v < dirs.size(); ++v) {
    out[v].true_to_world = view_frame(dirs[v], center);
    // The grid covers the silhouette's bounding box plus a margin, on a
    // lattice through the frame's origin (the object's centre).
    double x_lo = std::numeric_limits<double>::max(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
    for (const Vec3f& p : mesh.positions) {
      const Vec3f q = out[v].true_to_world.to_scan(p);
      x_lo = std::min(x_lo, double{q.x});
      x_hi = std::max(x_hi, double{q.x});
      y_lo = std::min(y_lo, double{q.y});
      y_hi = std::max(y_hi, double{q.y});
    }
    ViewGrid& g = grids[v];
    g.spacing = spacing;
    const double c_lo = std::floor(x_lo / spacing) - opts.margin_cells;
    const double c_hi = std::ceil(x_hi / spacing) + opts.margin_cells;
    const double r_lo = std::floor(y_lo / spacing) - opts.margin_cells;
    const double r_hi = std::ceil(y_hi / spacing) + opts.margin_cells;
    const double cells = (c_hi - c_lo + 1) * (r_hi - r_lo + 1);
    if (cells > static_cast<double>(kMaxCells))
      throw InputError(
          fmt::format("simulate: spacing {} m gives a grid of {:.0f} cells (more than {})", spacing, cells, kMaxCells));
    g.x0 = c_lo * spacing;
    g.y0 = r_lo * spacing;
    g.cols = static_cast<int>(c_hi - c_lo + 1);
    g.rows = static_cast<int>(r_hi - r_lo + 1);
  }

  tbb::parallel_for(std::size_t{0}, dirs.size(), [&](std::size_t v) {
    std::mt19937_64 rng(mix(opts.seed * 1000003ULL + v));
    const TableView table(out[v].true_to_world, dirs[v], table_top);
    out[v].scan = scan_view(mesh, out[v].true_to_world, grids[v], center, table, opts, rng);
    out[v].scan.name = fmt::format("scan_{}.ply", v);
    out[v].to_world = out[v].true_to_world;
    if (opts.misalign_translation_m > 0 || opts.misalign_rotation_rad > 0)
      out[v].to_world = compose(out[v].true_to_world,
                                random_motion(center, opts.misalign_translation_m, opts.misalign_rotation_rad, rng));
  });
  return out;
}

void write_scans(const std::filesystem::path& dir, std::span<const SimulatedScan> scans, ScanFormat format) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw IoError(fmt::format("{}: cannot create directory: {}", dir.string(), ec.message()));
  std::vector<ConfEntry> entries;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const std::string file = fmt::format("scan_{}.ply", i);
    write_range_scan(scans[i].scan, dir / file, format);
    entries.push_back({file, scans[i].to_world, static_cast<int>(i + 1)});
  }
  write_conf(entries, dir / "scans.conf");
}

}  // namespace holefill::scan
