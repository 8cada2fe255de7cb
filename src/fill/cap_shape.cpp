// The geometry behind each cap's shape (detail/cap_shape.h).
#include "fill/detail/cap_shape.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace holefill::fill::detail {
namespace {

// The triangles round every vertex, in compressed rows.
struct TrianglesAround {
  std::vector<std::uint32_t> offsets;  // size V + 1
  std::vector<std::uint32_t> triangles;
  std::span<const std::uint32_t> of(std::uint32_t v) const {
    return {triangles.data() + offsets[v], triangles.data() + offsets[v + 1]};
  }
};

TrianglesAround triangles_around(const Mesh& mesh) {
  const std::size_t n = mesh.positions.size();
  TrianglesAround around;
  around.offsets.assign(n + 1, 0);
  for (const auto& t : mesh.triangles)
    for (const std::uint32_t v : t) ++around.offsets[v + 1];
  for (std::size_t v = 0; v < n; ++v) around.offsets[v + 1] += around.offsets[v];
  around.triangles.resize(around.offsets[n]);
  std::vector<std::uint32_t> fill(around.offsets.begin(), around.offsets.end() - 1);
  for (std::uint32_t t = 0; t < mesh.triangles.size(); ++t)
    for (const std::uint32_t v : mesh.triangles[t]) around.triangles[fill[v]++] = t;
  return around;
}

Vec3f area_normal(std::span<const Vec3f> p, const std::array<std::uint32_t, 3>& t) {
  return cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]);
}

double angle_deg(Vec3f a, Vec3f b) {
  const double c = std::clamp(static_cast<double>(dot(normalized(a), normalized(b))), -1.0, 1.0);
  return std::acos(c) * 180 / std::numbers::pi;
}

// The plane of `points` by principal components: centre, unit normal
// (smallest axis) and two in-plane axes.
struct Plane {
  Eigen::Vector3d center, normal, u, v;
};
Plane fit_plane(std::span<const Vec3f> points) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const Vec3f& p : points) c += Eigen::Vector3d(p.x, p.y, p.z);
  c /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Vec3f& p : points) {
    const Eigen::Vector3d d = Eigen::Vector3d(p.x, p.y, p.z) - c;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);  // eigenvalues ascending
  return {c, eig.eigenvectors().col(0), eig.eigenvectors().col(2), eig.eigenvectors().col(1)};
}

Vec3f to_vec(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

// How far into the observed surface the rim's angle is fitted: rings of
// vertices out to this many voxels, or half the rim's radius if less, and
// at least kMinRings rings (a fit needs a few).
constexpr double kBandVoxels = 8;
constexpr int kMinRings = 3, kMaxRings = 16;

// Rounds of pinning the corners a planar embedding folds (place_planar).
constexpr int kPlanarAttempts = 6;

}  // namespace

CapRegions cap_regions(const Mesh& mesh, std::span<const std::uint8_t> free) {
  const std::size_t n = mesh.positions.size();
  DisjointSets sets(n);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      if (free[t[k]] && free[t[(k + 1) % 3]]) sets.unite(t[k], t[(k + 1) % 3]);
  CapRegions caps;
  caps.region.assign(n, -1);
  std::vector<std::int32_t> id_of_root(n, -1);
  for (std::uint32_t v = 0; v < n; ++v) {
    if (!free[v]) continue;
    std::int32_t& id = id_of_root[sets.find(v)];
    if (id < 0) {
      id = static_cast<std::int32_t>(caps.vertices.size());
      caps.vertices.emplace_back();
    }
    caps.vertices[static_cast<std::size_t>(id)].push_back(v);
    caps.region[v] = id;
  }
  caps.triangles.resize(caps.vertices.size());
  for (std::uint32_t t = 0; t < mesh.triangles.size(); ++t) {
    std::int32_t last = -1;
    for (const std::uint32_t v : mesh.triangles[t]) {
      const std::int32_t r = caps.region[v];
      if (r >= 0 && r != last) caps.triangles[static_cast<std::size_t>(r)].push_back(t), last = r;
    }
  }
  // A triangle touching one cap twice (vertices 0 and 2) is listed twice above.
  for (auto& list : caps.triangles) list.erase(std::unique(list.begin(), list.end()), list.end());
  return caps;
}

std::vector<RimGeometry> measure_rims(const Mesh& mesh, const CapRegions& caps, double voxel_m) {
  const std::span<const Vec3f> p(mesh.positions);
  const TrianglesAround around = triangles_around(mesh);
  std::vector<RimGeometry> rims(caps.vertices.size());
  // Which cap's band a vertex was last put in, so nothing is reset between caps.
  std::vector<std::int32_t> stamp(p.size(), -1);
  for (std::size_t r = 0; r < caps.vertices.size(); ++r) {
    const auto cap = static_cast<std::int32_t>(r);
    std::vector<std::uint32_t> frontier;
    Vec3f lid_normal{};
    double edge_sum = 0;
    std::size_t edge_count = 0;
    for (const std::uint32_t t : caps.triangles[r]) {
      const auto& tri = mesh.triangles[t];
      lid_normal += area_normal(p, tri);
      for (int k = 0; k < 3; ++k) {
        edge_sum += norm(p[tri[(k + 1) % 3]] - p[tri[k]]);
        ++edge_count;
        const std::uint32_t v = tri[k];
        if (caps.region[v] < 0 && stamp[v] != cap) stamp[v] = cap, frontier.push_back(v);
      }
    }
    RimGeometry& rim = rims[r];
    rim.rim_vertices = frontier.size();
    if (frontier.size() < 3) continue;
    std::vector<Vec3f> rim_points;
    rim_points.reserve(frontier.size());
    for (const std::uint32_t v : frontier) rim_points.push_back(p[v]);
    const Plane plane = fit_plane(rim_points);
    Eigen::Vector3d normal = plane.normal;
    if (normal.dot(Eigen::Vector3d(lid_normal.x, lid_normal.y, lid_normal.z)) < 0) normal = -normal;
    rim.center = to_vec(plane.center);
    rim.normal = to_vec(normal);
    rim.axis_u = to_vec(plane.u);
    rim.axis_v = to_vec(normal.cross(plane.u));
    double r2 = 0, d2 = 0;
    for (const Vec3f& q : rim_points) {
      const Vec3f d = q - rim.center;
      const double h = dot(d, rim.normal);
      d2 += h * h;
      r2 += static_cast<double>(dot(d, d)) - h * h;
      rim.extent_m = std::max(rim.extent_m, static_cast<double>(norm(d)));
    }
    rim.rms_m = std::sqrt(d2 / static_cast<double>(rim_points.size()));
    rim.radius_m = std::sqrt(r2 / static_cast<double>(rim_points.size()));

    // Rings of observed vertices away from the rim, and the angle of each
    // one's normal to the plane, fitted as a line in the ring number.
    const double edge = edge_sum / static_cast<double>(std::max<std::size_t>(edge_count, 1));
    const double reach = std::min(kBandVoxels * voxel_m, rim.radius_m / 2);
    const int rings = std::clamp(static_cast<int>(std::ceil(reach / std::max(edge, 1e-12))), kMinRings, kMaxRings);
    double sk = 0, sa = 0, skk = 0, ska = 0;
    std::size_t count = 0;
    for (int k = 1; k <= rings && !frontier.empty(); ++k) {
      std::vector<std::uint32_t> next;
      for (const std::uint32_t v : frontier)
        for (const std::uint32_t t : around.of(v))
          for (const std::uint32_t w : mesh.triangles[t])
            if (caps.region[w] < 0 && stamp[w] != cap) stamp[w] = cap, next.push_back(w);
      for (const std::uint32_t v : next) {
        Vec3f n{};
        for (const std::uint32_t t : around.of(v)) n += area_normal(p, mesh.triangles[t]);
        if (!(norm(n) > 0)) continue;
        const double a = angle_deg(n, rim.normal);
        sk += k, sa += a, skk += double{1} * k * k, ska += k * a;
        ++count;
      }
      frontier.swap(next);
    }
    if (count < 2) continue;
    const auto c = static_cast<double>(count);
    const double var = skk - sk * sk / c;
    const double slope = var > 0 ? (ska - sk * sa / c) / var : 0.0;  // degrees per ring
    rim.rim_angle_deg = std::clamp(sa / c - slope * sk / c, 0.0, 180.0);
    rim.turn = slope * std::numbers::pi / 180 / std::max(edge, 1e-12) * rim.radius_m;
  }
  return rims;
}

bool place_planar(const Mesh& mesh, const CapRegions& caps, std::size_t cap, const RimGeometry& rim,
                  std::vector<Vec3f>& positions) {
  using SparseMatrix = Eigen::SparseMatrix<double>;
  const auto own = static_cast<std::int32_t>(cap);
  const std::vector<std::uint32_t>& free = caps.vertices[cap];
  const auto nf = static_cast<Eigen::Index>(free.size());
  const auto local = [&](std::uint32_t v) {
    return static_cast<Eigen::Index>(std::lower_bound(free.begin(), free.end(), v) - free.begin());
  };
  // Each free vertex's neighbours, once each.
  std::vector<std::vector<std::uint32_t>> neighbours(free.size());
  for (const std::uint32_t t : caps.triangles[cap]) {
    const auto& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      if (caps.region[tri[k]] != own) continue;
      auto& row = neighbours[static_cast<std::size_t>(local(tri[k]))];
      row.push_back(tri[(k + 1) % 3]);
      row.push_back(tri[(k + 2) % 3]);
    }
  }
  for (auto& row : neighbours) {
    std::sort(row.begin(), row.end());
    row.erase(std::unique(row.begin(), row.end()), row.end());
  }
  const auto in_plane = [&](const Vec3f& q) {
    const Vec3f d = q - rim.center;
    return Eigen::Vector2d(dot(d, rim.axis_u), dot(d, rim.axis_v));
  };
  // The plane: the rim's orientation, at the lid's height (the median of
  // its vertices' heights over the rim's plane). Where the observed surface
  // stops short of what stood under it, the cut's lid lies where the
  // carving ends, at the table.
  std::vector<float> heights;
  heights.reserve(free.size());
  for (const std::uint32_t v : free) heights.push_back(dot(positions[v] - rim.center, rim.normal));
  std::nth_element(heights.begin(), heights.begin() + static_cast<std::ptrdiff_t>(heights.size() / 2), heights.end());
  const Vec3f origin = rim.center + rim.normal * heights[heights.size() / 2];
  const auto at = [&](const Eigen::Vector2d& uv) {
    return origin + rim.axis_u * static_cast<float>(uv.x()) + rim.axis_v * static_cast<float>(uv.y());
  };
  double area = 0;
  for (const std::uint32_t t : caps.triangles[cap]) area += norm(area_normal(positions, mesh.triangles[t]));
  const double min_area = 1e-6 * area / static_cast<double>(caps.triangles[cap].size());

  // Free vertices pinned in the plane: where a rim edge is locally concave
  // the embedding puts the free corner of its triangle beyond it; that
  // corner is then pinned inside the edge and the rest solved again.
  std::vector<std::optional<Eigen::Vector2d>> pinned(free.size());
  std::vector<Vec3f> placed = positions;
  for (int attempt = 0; attempt < kPlanarAttempts; ++attempt) {
    std::vector<Eigen::Triplet<double>> triplets;
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(nf, 2);
    for (Eigen::Index i = 0; i < nf; ++i) {
      if (const auto& p = pinned[static_cast<std::size_t>(i)]) {
        triplets.emplace_back(i, i, 1.0);
        rhs.row(i) = p->transpose();
        continue;
      }
      const auto& row = neighbours[static_cast<std::size_t>(i)];
      triplets.emplace_back(i, i, static_cast<double>(row.size()));
      for (const std::uint32_t w : row) {
        if (caps.region[w] != own)
          rhs.row(i) += in_plane(mesh.positions[w]).transpose();
        else if (const auto& q = pinned[static_cast<std::size_t>(local(w))])
          rhs.row(i) += q->transpose();
        else
          triplets.emplace_back(i, local(w), -1.0);
      }
    }
    SparseMatrix system(nf, nf);
    system.setFromTriplets(triplets.begin(), triplets.end());
    const Eigen::SimplicialLDLT<SparseMatrix> solver(system);
    if (solver.info() != Eigen::Success) return false;
    const Eigen::MatrixXd uv = solver.solve(rhs);
    if (solver.info() != Eigen::Success || !uv.allFinite()) return false;
    for (Eigen::Index i = 0; i < nf; ++i) placed[free[static_cast<std::size_t>(i)]] = at(uv.row(i).transpose());

    // Every triangle of the cap has some area, and faces the plane's outside:
    // exactly, with its three corners in the plane; not against it, with a
    // corner on the rim (between a rim edge that runs across the plane and
    // the plane, a triangle stands on edge at the cap's sharp rim).
    bool fixable = true, flipped = false;
    for (const std::uint32_t t : caps.triangles[cap]) {
      const auto& tri = mesh.triangles[t];
      const Vec3f normal = area_normal(placed, tri);
      const bool in_plane_only = caps.region[tri[0]] == own && caps.region[tri[1]] == own && caps.region[tri[2]] == own;
      if (in_plane_only ? dot(normal, rim.normal) > min_area
                        : norm(normal) > min_area && dot(normal, rim.normal) > -0.5f * norm(normal))
        continue;
      flipped = true;
      int k = 0;
      while (k < 3 && caps.region[tri[k]] != own) ++k;
      const std::uint32_t a = tri[(k + 1) % 3], b = tri[(k + 2) % 3];
      if (caps.region[a] == own || caps.region[b] == own || pinned[static_cast<std::size_t>(local(tri[k]))]) {
        fixable = false;
        continue;
      }
      // Half the edge's length inside its midpoint, on the side that faces
      // the plane's outside with (a, b).
      const Eigen::Vector2d pa = in_plane(mesh.positions[a]), pb = in_plane(mesh.positions[b]);
      const Eigen::Vector2d edge = pb - pa;
      Eigen::Vector2d inward(-edge.y(), edge.x());
      const Vec3f probe = at(0.5 * (pa + pb) + 0.5 * inward);
      if (dot(cross(mesh.positions[b] - mesh.positions[a], probe - mesh.positions[a]), rim.normal) < 0)
        inward = -inward;
      pinned[static_cast<std::size_t>(local(tri[k]))] = 0.5 * (pa + pb) + 0.5 * inward;
    }
    if (!flipped) {
      for (const std::uint32_t v : free) positions[v] = placed[v];
      return true;
    }
    if (!fixable) return false;
  }
  return false;
}

TrianglePairs triangle_pairs(const Mesh& mesh, const CapRegions& caps, std::size_t cap) {
  struct Side {
    std::uint64_t edge;  // its sorted ends
    std::uint32_t triangle;
  };
  std::vector<Side> sides;
  sides.reserve(3 * caps.triangles[cap].size());
  for (const std::uint32_t t : caps.triangles[cap]) {
    const auto& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = std::min(tri[k], tri[(k + 1) % 3]), b = std::max(tri[k], tri[(k + 1) % 3]);
      sides.push_back({(std::uint64_t{a} << 32) | b, t});
    }
  }
  std::sort(sides.begin(), sides.end(), [](const Side& a, const Side& b) { return a.edge < b.edge; });
  TrianglePairs pairs;
  for (std::size_t i = 0; i + 1 < sides.size(); ++i)
    if (sides[i].edge == sides[i + 1].edge) pairs.push_back({sides[i].triangle, sides[i + 1].triangle});
  return pairs;
}

std::vector<std::uint32_t> folded_triangles(const Mesh& mesh, std::span<const Vec3f> positions, const CapRegions& caps,
                                            std::size_t cap, const TrianglePairs& pairs, double& max_bend_deg) {
  std::vector<std::uint32_t> folded;
  for (const std::uint32_t t : caps.triangles[cap])
    if (!(norm(area_normal(positions, mesh.triangles[t])) > 0)) folded.push_back(t);
  max_bend_deg = 0;
  for (const auto& [a, b] : pairs) {
    const double bend = angle_deg(area_normal(positions, mesh.triangles[a]), area_normal(positions, mesh.triangles[b]));
    max_bend_deg = std::max(max_bend_deg, bend);
    if (bend > kMaxBendDeg) folded.push_back(a), folded.push_back(b);
  }
  std::sort(folded.begin(), folded.end());
  folded.erase(std::unique(folded.begin(), folded.end()), folded.end());
  return folded;
}

std::size_t out_of_reach(std::span<const Vec3f> positions, std::span<const Vec3f> lid_positions, const CapRegions& caps,
                         std::size_t cap, const RimGeometry& rim, double voxel_m) {
  const double max_move = rim.radius_m + voxel_m, max_distance = 1.25 * rim.extent_m + voxel_m;
  std::size_t count = 0;
  for (const std::uint32_t v : caps.vertices[cap])
    count += norm(positions[v] - lid_positions[v]) > max_move || norm(positions[v] - rim.center) > max_distance;
  return count;
}

}  // namespace holefill::fill::detail
