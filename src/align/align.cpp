// Multi-view point-to-plane ICP over a pose graph (align.h for the method).
#include "align/align.h"
#include "core/parallel.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <nanoflann.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>

namespace holefill::align {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

constexpr double kPi = 3.14159265358979323846;

// world = rotation * p_scan + translation.
struct Pose {
  Mat3 rotation = Mat3::Identity();
  Vec3 translation = Vec3::Zero();

  Vec3 apply(const Vec3& p) const { return rotation * p + translation; }
};

Vec3 to_eigen(Vec3f v) { return {v.x, v.y, v.z}; }
Vec3f to_vec3f(const Vec3& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

Pose pose_of(const scan::RigidTransform& x) {
  Pose p;
  for (int k = 0; k < 3; ++k) {
    Vec3f e{};
    e[k] = 1;
    p.rotation.col(k) = to_eigen(x.direction_to_world(e));
  }
  p.translation = to_eigen(x.t);
  return p;
}

scan::RigidTransform transform_of(const Pose& p) {
  // Re-orthonormalised through a quaternion, against drift over iterations.
  const Mat3 r = Eigen::Quaterniond(p.rotation).normalized().toRotationMatrix();
  return scan::transform_from_axes(to_vec3f(r.col(0)), to_vec3f(r.col(1)), to_vec3f(r.col(2)), to_vec3f(p.translation));
}

// A scan as ICP sees it: its points, normals and confidences in its own
// frame, a k-d tree over all its points, and the indices of its samples.
struct Cloud {
  const std::vector<Vec3f>* points = nullptr;

  std::size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(std::size_t i, int dim) const { return (*points)[i][dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>, Cloud, 3, std::uint32_t>;

struct ScanData {
  const scan::AlignedScan* scan = nullptr;
  std::vector<Vec3f> normals;  // smoothed, scan frame
  Cloud cloud;
  std::unique_ptr<KdTree> tree;
  std::vector<std::uint32_t> samples;
  Vec3 centroid = Vec3::Zero();  // of the samples, scan frame
  double radius = 0;             // of the samples about their centroid
  std::array<Vec3, 2> box{};     // bounds of the samples, scan frame
};

// At most one sample per square of sample_spacing_m in the scan's image
// plane (the first confident grid point in it, in grid order): a spacing in
// metres whatever the grid's resolution or interlacing.
std::vector<std::uint32_t> pick_samples(const scan::AlignedScan& s, const AlignOptions& opts) {
  // Points cover about count * grid_spacing^2 of the image plane.
  const double spacing =
      opts.sample_spacing_m > 0
          ? opts.sample_spacing_m
          : std::max(1e-9, s.mesh.grid_spacing_m * std::sqrt(static_cast<double>(s.scan.points.size()) /
                                                             static_cast<double>(opts.target_samples)));
  std::vector<std::pair<std::uint64_t, std::uint32_t>> binned;
  binned.reserve(s.scan.points.size());
  for (const std::int32_t i : s.scan.grid) {
    if (i < 0 || s.mesh.confidence[static_cast<std::size_t>(i)] < opts.min_confidence) continue;
    const Vec3f p = s.scan.points[static_cast<std::size_t>(i)];
    const auto bin = [&](float v) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / spacing)) + (1 << 30));
    };
    binned.emplace_back((bin(p.y) << 32) | (bin(p.x) & 0xffffffffu), static_cast<std::uint32_t>(i));
  }
  std::stable_sort(binned.begin(), binned.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::uint32_t> samples;
  for (std::size_t k = 0; k < binned.size(); ++k)
    if (k == 0 || binned[k].first != binned[k - 1].first) samples.push_back(binned[k].second);
  return samples;
}

// The nearest point within a radius: a k-d tree search that prunes every
// branch farther than the radius from the start, as far queries are most
// of them.
class NearestWithin {
 public:
  using DistanceType = float;
  using IndexType = std::uint32_t;
  explicit NearestWithin(float radius_sq) : best_(radius_sq) {}
  // Starts from a known point at d2 (< the radius squared): the search then
  // prunes every branch farther than it, and finds a strictly nearer point
  // if there is one.
  NearestWithin(float d2, std::uint32_t index) : best_(d2), index_(index), found_(true) {}
  void init() {}
  std::size_t size() const { return found_ ? 1 : 0; }
  bool full() const { return true; }
  bool addPoint(float d2, std::uint32_t index) {
    if (d2 < best_) {
      best_ = d2;
      index_ = index;
      found_ = true;
    }
    return true;
  }
  float worstDist() const { return best_; }
  bool found() const { return found_; }
  std::uint32_t index() const { return index_; }
  float distance_sq() const { return best_; }

 private:
  float best_;
  std::uint32_t index_ = 0;
  bool found_ = false;
};

// The triangulation's normals averaged over a window of the grid
// (kNormalWindow cells each way): per-vertex normals of a noisy scan tilt
// with the noise of the very point they belong to, which biases the
// point-to-plane residual; the average over about 25 points does not.
constexpr int kNormalWindow = 2;

std::vector<Vec3f> smoothed_normals(const scan::AlignedScan& s) {
  std::vector<Vec3f> out(s.scan.points.size(), Vec3f{0, 0, 1});
  for (int r = 0; r < s.scan.rows; ++r)
    for (int c = 0; c < s.scan.cols; ++c) {
      const std::int32_t i = s.scan.grid[static_cast<std::size_t>(r) * s.scan.cols + c];
      if (i < 0) continue;
      Vec3f sum{};
      for (int rr = std::max(0, r - kNormalWindow); rr <= std::min(s.scan.rows - 1, r + kNormalWindow); ++rr)
        for (int cc = std::max(0, c - kNormalWindow); cc <= std::min(s.scan.cols - 1, c + kNormalWindow); ++cc) {
          const std::int32_t k = s.scan.grid[static_cast<std::size_t>(rr) * s.scan.cols + cc];
          if (k >= 0) sum += s.mesh.normals[static_cast<std::size_t>(k)];
        }
      const Vec3f n = normalized(sum);
      if (n != Vec3f{}) out[static_cast<std::size_t>(i)] = n;
    }
  return out;
}

// One match of a sample of scan `from` to a point of scan `to`, world frame.
struct Match {
  Vec3 p, q, n;     // sample, matched point, its normal
  double weight;    // confidences times the Tukey biweight
  double residual;  // n . (p - q)
};

// No nearest point known for a sample.
constexpr std::uint32_t kNoHint = UINT32_MAX;

// Calls visit(match) for every sample of `from` that matches a point of
// `to` within `distance` at the given poses, in sample order. `hints` holds,
// per sample, the nearest point of `to` found last time (or kNoHint); it is
// updated. The search starts from that point when it is still within the
// distance, which finds the same nearest point with far fewer tree nodes,
// as the poses move by a fraction of the distance between iterations.
template <class Visit>
void for_each_match(const ScanData& from, const ScanData& to, const Pose& pose_from, const Pose& pose_to,
                    double distance, double cos_normal, float min_confidence, std::vector<std::uint32_t>& hints,
                    Visit&& visit) {
  if (hints.size() != from.samples.size()) hints.assign(from.samples.size(), kNoHint);
  // from's frame -> to's frame, for the query; the match is then read in world.
  const Mat3 r = pose_to.rotation.transpose() * pose_from.rotation;
  const Vec3 t = pose_to.rotation.transpose() * (pose_from.translation - pose_to.translation);
  const auto& from_points = from.scan->scan.points;
  const auto& from_normals = from.normals;
  const auto& to_points = to.scan->scan.points;
  const auto& to_normals = to.normals;
  const auto& to_confidence = to.scan->mesh.confidence;
  const auto& from_confidence = from.scan->mesh.confidence;
  const float max_d2 = static_cast<float>(distance * distance);
  for (std::size_t k = 0; k < from.samples.size(); ++k) {
    const std::uint32_t i = from.samples[k];
    const Vec3 p_local = to_eigen(from_points[i]);
    const Vec3 p_to = r * p_local + t;
    // Cheap rejection: outside to's bounds (grown by the distance) there is no match.
    bool outside = false;
    for (int a = 0; a < 3; ++a) outside |= p_to[a] < to.box[0][a] - distance || p_to[a] > to.box[1][a] + distance;
    if (outside) continue;
    const float query[3] = {static_cast<float>(p_to.x()), static_cast<float>(p_to.y()), static_cast<float>(p_to.z())};
    NearestWithin nearest(max_d2);
    if (hints[k] != kNoHint) {
      const Vec3f& h = to_points[hints[k]];
      const float dx = query[0] - h.x, dy = query[1] - h.y, dz = query[2] - h.z;
      const float d2 = dx * dx + dy * dy + dz * dz;  // as nanoflann's L2_Simple_Adaptor sums it
      if (d2 < max_d2) nearest = NearestWithin(d2, hints[k]);
    }
    to.tree->findNeighbors(nearest, query, nanoflann::SearchParams());
    hints[k] = nearest.found() ? nearest.index() : kNoHint;
    if (!nearest.found()) continue;
    const std::uint32_t j = nearest.index();
    if (to_confidence[j] < min_confidence) continue;
    const Vec3 n_to = to_eigen(to_normals[j]);
    if ((r * to_eigen(from_normals[i])).dot(n_to) < cos_normal) continue;
    Match m;
    m.p = pose_from.apply(p_local);
    m.q = pose_to.apply(to_eigen(to_points[j]));
    m.n = pose_to.rotation * n_to;
    m.residual = m.n.dot(m.p - m.q);
    const double u = m.residual / distance;
    if (std::abs(u) >= 1) continue;
    m.weight = double{from_confidence[i]} * double{to_confidence[j]} * (1 - u * u) * (1 - u * u);
    visit(m);
  }
}

struct PairStats {
  std::size_t matches = 0;
  std::vector<float> residuals;  // |r|, for the median and p90
};

Residuals summarize(std::vector<float> r) {
  Residuals out;
  out.matches = r.size();
  if (r.empty()) return out;
  const auto at = [&](double q) {
    const auto k = static_cast<std::ptrdiff_t>(std::min<double>(r.size() - 1, std::floor(q * (r.size() - 1) + 0.5)));
    std::nth_element(r.begin(), r.begin() + k, r.end());
    return double{r[static_cast<std::size_t>(k)]};
  };
  out.median_m = at(0.5);
  out.p90_m = at(0.9);
  return out;
}

void validate(std::span<const scan::AlignedScan> scans, const AlignOptions& o) {
  auto positive = [](double v) { return v > 0 && std::isfinite(v); };
  if (scans.empty()) throw InputError("align: no scans");
  if (!positive(o.initial_distance_m)) throw InputError("align: initial_distance_m must be a positive length");
  if (!positive(o.final_distance_m) || o.final_distance_m > o.initial_distance_m)
    throw InputError(fmt::format("align: final_distance_m {} not in (0, initial_distance_m = {}]", o.final_distance_m,
                                 o.initial_distance_m));
  if (!(o.sample_spacing_m >= 0 && std::isfinite(o.sample_spacing_m)))
    throw InputError("align: sample_spacing_m must be a length >= 0");
  if (o.target_samples < 100 || o.target_samples > 10'000'000)
    throw InputError(fmt::format("align: target_samples {} not in [100, 10^7]", o.target_samples));
  if (!positive(o.residual_distance_m)) throw InputError("align: residual_distance_m must be a positive length");
  if (!positive(o.tolerance_m)) throw InputError("align: tolerance_m must be a positive length");
  if (!(o.min_confidence >= 0 && o.min_confidence < 1))
    throw InputError(fmt::format("align: min_confidence {} not in [0, 1)", o.min_confidence));
  if (!(o.max_normal_angle_deg > 0 && o.max_normal_angle_deg <= 90))
    throw InputError(fmt::format("align: max_normal_angle_deg {} not in (0, 90]", o.max_normal_angle_deg));
  if (!(o.min_overlap > 0 && o.min_overlap <= 1))
    throw InputError(fmt::format("align: min_overlap {} not in (0, 1]", o.min_overlap));
  if (o.max_iterations_per_stage < 1 || o.max_iterations_per_stage > 1000)
    throw InputError(fmt::format("align: max_iterations_per_stage {} not in [1, 1000]", o.max_iterations_per_stage));
  if (o.fixed_scan < 0 || static_cast<std::size_t>(o.fixed_scan) >= scans.size())
    throw InputError(fmt::format("align: fixed_scan {} not in [0, {})", o.fixed_scan, scans.size()));
  if (o.threads < 0) throw InputError("align: threads must be >= 0");
  for (const scan::AlignedScan& s : scans)
    if (s.mesh.normals.size() != s.scan.points.size() || s.mesh.confidence.size() != s.scan.points.size() ||
        s.scan.grid.size() != static_cast<std::size_t>(s.scan.rows) * s.scan.cols)
      throw InputError(fmt::format("align: scan {} is not triangulated (normals and confidence missing)", s.scan.name));
}

class Aligner {
 public:
  Aligner(std::span<const scan::AlignedScan> scans, std::span<const scan::RigidTransform> poses,
          const AlignOptions& opts)
      : opts_(opts), cos_normal_(std::cos(opts.max_normal_angle_deg * kPi / 180.0)) {
    data_.resize(scans.size());
    poses_.reserve(scans.size());
    for (const scan::RigidTransform& p : poses) poses_.push_back(pose_of(p));
    tbb::parallel_for(std::size_t{0}, scans.size(), [&](std::size_t i) {
      ScanData& d = data_[i];
      d.scan = &scans[i];
      d.cloud.points = &scans[i].scan.points;
      d.normals = smoothed_normals(scans[i]);
      d.tree = std::make_unique<KdTree>(3, d.cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
      d.samples = pick_samples(scans[i], opts);
      d.box = {Vec3::Constant(1e30), Vec3::Constant(-1e30)};
      for (const std::uint32_t k : d.samples) {
        const Vec3 p = to_eigen(scans[i].scan.points[k]);
        d.centroid += p;
        d.box[0] = d.box[0].cwiseMin(p);
        d.box[1] = d.box[1].cwiseMax(p);
      }
      if (!d.samples.empty()) d.centroid /= static_cast<double>(d.samples.size());
      for (const std::uint32_t k : d.samples)
        d.radius = std::max(d.radius, (to_eigen(scans[i].scan.points[k]) - d.centroid).norm());
    });
    // The rotation centre of every update: the samples' centroid, so that
    // rotation and translation unknowns are well separated.
    std::size_t count = 0;
    for (std::size_t i = 0; i < data_.size(); ++i) {
      center_ += static_cast<double>(data_[i].samples.size()) * poses_[i].apply(data_[i].centroid);
      count += data_[i].samples.size();
    }
    if (count > 0) center_ /= static_cast<double>(count);
    for (std::size_t a = 0; a < data_.size(); ++a)
      for (std::size_t b = a + 1; b < data_.size(); ++b)
        candidates_.push_back({static_cast<int>(a), static_cast<int>(b)});
    hints_.resize(candidates_.size());
  }

  // Matches and residuals of every candidate pair at `distance`.
  std::vector<PairStats> measure(double distance) const {
    std::vector<PairStats> stats(candidates_.size());
    tbb::parallel_for(std::size_t{0}, candidates_.size(), [&](std::size_t k) {
      const auto [a, b] = candidates_[k];
      PairStats& s = stats[k];
      const auto add = [&](const Match& m) {
        ++s.matches;
        s.residuals.push_back(static_cast<float>(std::abs(m.residual)));
      };
      for_each_match(data_[a], data_[b], poses_[a], poses_[b], distance, cos_normal_, opts_.min_confidence,
                     hints_[k][0], add);
      for_each_match(data_[b], data_[a], poses_[b], poses_[a], distance, cos_normal_, opts_.min_confidence,
                     hints_[k][1], add);
    });
    return stats;
  }

  double overlap(std::size_t k, std::size_t matches) const {
    const auto [a, b] = candidates_[k];
    const std::size_t n = data_[a].samples.size() + data_[b].samples.size();
    return n == 0 ? 0.0 : static_cast<double>(matches) / static_cast<double>(n);
  }

  // Picks the edges of the pose graph and the fixed scan of every part.
  void build_graph(const std::vector<PairStats>& at_initial, AlignResult& result) {
    const std::size_t n = data_.size();
    DisjointSets parts(n);
    const auto find = [&](int v) { return static_cast<int>(parts.find(static_cast<std::uint32_t>(v))); };
    std::vector<bool> connected(n, false);
    for (std::size_t k = 0; k < candidates_.size(); ++k) {
      if (at_initial[k].matches < opts_.min_matches || overlap(k, at_initial[k].matches) < opts_.min_overlap) continue;
      edges_.push_back(k);
      const auto [a, b] = candidates_[k];
      connected[a] = connected[b] = true;
      parts.unite(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b));
    }
    // One fixed scan per part: the requested one in its part, else the
    // lowest-numbered scan.
    fixed_.assign(n, false);
    std::vector<bool> part_has_fixed(n, false);
    const int wanted = opts_.fixed_scan;
    fixed_[wanted] = part_has_fixed[find(wanted)] = true;
    for (std::size_t i = 0; i < n; ++i) {
      const int root = find(static_cast<int>(i));
      if (!part_has_fixed[root]) fixed_[i] = part_has_fixed[root] = true;
    }
    result.parts = static_cast<int>(std::count(part_has_fixed.begin(), part_has_fixed.end(), true));
    result.edges = static_cast<int>(edges_.size());
    result.scans.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      result.scans[i].samples = data_[i].samples.size();
      result.scans[i].fixed = fixed_[i] && connected[i];
      result.scans[i].isolated = !connected[i];
    }
    // Unknowns: 6 per free scan (rotation then translation).
    unknown_.assign(n, -1);
    int next = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (!fixed_[i]) unknown_[i] = 6 * next++;
    unknowns_ = 6 * next;
  }

  struct Step {
    double moved = 0;  // the largest motion of any scan's samples, metres
    double cost = 0;   // mean weighted squared residual before the step, m^2
  };

  // One linearised solve at `distance`.
  Step iterate(double distance) {
    if (unknowns_ == 0) return {};
    struct Block {
      Mat12 h = Mat12::Zero();
      Vec12 g = Vec12::Zero();
      // Per side: the matches' weight, and their weight times the squared
      // distance from the rotation centre (for the damping).
      std::array<double, 2> weight{}, lever{};
      double cost = 0, cost_weight = 0;  // sum of w r^2, and of w
    };
    std::vector<Block> blocks(edges_.size());
    tbb::parallel_for(std::size_t{0}, edges_.size(), [&](std::size_t e) {
      const auto [a, b] = candidates_[edges_[e]];
      Block& block = blocks[e];
      // Unknowns [0, 6) move scan a, [6, 12) scan b; the matched point of
      // the other scan moves with it, hence the sign.
      const auto add = [&](const Match& m, int from_offset, int to_offset) {
        Vec12 j;
        j.segment<3>(from_offset) = (m.p - center_).cross(m.n);
        j.segment<3>(from_offset + 3) = m.n;
        j.segment<3>(to_offset) = -(m.q - center_).cross(m.n);
        j.segment<3>(to_offset + 3) = -m.n;
        block.h.noalias() += m.weight * j * j.transpose();
        block.g.noalias() -= m.weight * m.residual * j;
        block.cost += m.weight * m.residual * m.residual;
        block.cost_weight += m.weight;
        block.weight[from_offset / 6] += m.weight;
        block.weight[to_offset / 6] += m.weight;
        block.lever[from_offset / 6] += m.weight * (m.p - center_).squaredNorm();
        block.lever[to_offset / 6] += m.weight * (m.q - center_).squaredNorm();
      };
      auto& hints = hints_[edges_[e]];
      for_each_match(data_[a], data_[b], poses_[a], poses_[b], distance, cos_normal_, opts_.min_confidence, hints[0],
                     [&](const Match& m) { add(m, 0, 6); });
      for_each_match(data_[b], data_[a], poses_[b], poses_[a], distance, cos_normal_, opts_.min_confidence, hints[1],
                     [&](const Match& m) { add(m, 6, 0); });
    });
    // Assembled in edge order: the same sums for any thread count.
    std::vector<Eigen::Triplet<double>> triplets;
    Eigen::VectorXd g = Eigen::VectorXd::Zero(unknowns_);
    Eigen::VectorXd weight = Eigen::VectorXd::Zero(unknowns_ / 6), lever = Eigen::VectorXd::Zero(unknowns_ / 6);
    for (std::size_t e = 0; e < edges_.size(); ++e) {
      const auto [a, b] = candidates_[edges_[e]];
      const int offset[2] = {unknown_[a], unknown_[b]};
      for (int s = 0; s < 2; ++s) {
        if (offset[s] < 0) continue;
        g.segment<6>(offset[s]) += blocks[e].g.segment<6>(6 * s);
        for (int t = 0; t < 2; ++t) {
          if (offset[t] < 0) continue;
          for (int r = 0; r < 6; ++r)
            for (int c = 0; c < 6; ++c) {
              const double v = blocks[e].h(6 * s + r, 6 * t + c);
              if (v != 0) triplets.emplace_back(offset[s] + r, offset[t] + c, v);
            }
        }
        weight[offset[s] / 6] += blocks[e].weight[s];
        lever[offset[s] / 6] += blocks[e].lever[s];
      }
    }
    // Damping of the step (Levenberg): moving a scan by d costs as much as
    // kDamping of its matches pulled by d, so that directions no match
    // constrains (a scan sliding along a symmetric surface: a plane, a
    // cylinder, the ring of a torus) stay nearly still instead of making
    // the system singular. It damps the step, not the pose (the fixed point
    // is the same), and it is kept small: damping in proportion to each
    // scan's own stiffness (Marquardt's) would anchor every scan to its
    // current pose and slow the soft collective modes of a ring of scans,
    // which are exactly the errors that accumulate around a turntable.
    constexpr double kDamping = 1e-3;
    for (int k = 0; k < unknowns_ / 6; ++k) {
      const double translation = kDamping * weight[k] + 1e-30;
      const double rotation = kDamping * lever[k] + 1e-30;
      for (int r = 0; r < 3; ++r) {
        triplets.emplace_back(6 * k + r, 6 * k + r, rotation);
        triplets.emplace_back(6 * k + 3 + r, 6 * k + 3 + r, translation);
      }
    }
    Eigen::SparseMatrix<double> h(unknowns_, unknowns_);
    h.setFromTriplets(triplets.begin(), triplets.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(h);
    if (solver.info() != Eigen::Success) throw NumericError("align: the pose graph's system cannot be factored");
    const Eigen::VectorXd x = solver.solve(g);
    if (solver.info() != Eigen::Success || !x.allFinite())
      throw NumericError("align: the pose graph's system has no finite solution");

    Step step;
    double cost_weight = 0;
    for (const Block& b : blocks) {
      step.cost += b.cost;
      cost_weight += b.cost_weight;
    }
    if (cost_weight > 0) step.cost /= cost_weight;
    double& largest = step.moved;
    for (std::size_t i = 0; i < data_.size(); ++i) {
      if (unknown_[i] < 0) continue;
      const Vec3 omega = x.segment<3>(unknown_[i]);
      const Vec3 dt = x.segment<3>(unknown_[i] + 3);
      const double angle = omega.norm();
      const Mat3 dr = angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Mat3::Identity();
      Pose& p = poses_[i];
      const Vec3 centroid_before = p.apply(data_[i].centroid);
      p.rotation = dr * p.rotation;
      p.translation = dr * (p.translation - center_) + center_ + dt;
      largest = std::max(largest, (p.apply(data_[i].centroid) - centroid_before).norm() + angle * data_[i].radius);
    }
    return step;
  }

  void report_pairs(const std::vector<PairStats>& before, const std::vector<PairStats>* after,
                    const std::vector<PairStats>& at_initial, AlignResult& result) const {
    std::vector<bool> is_edge(candidates_.size(), false);
    for (const std::size_t k : edges_) is_edge[k] = true;
    std::vector<float> all_before, all_after;
    for (std::size_t k = 0; k < candidates_.size(); ++k) {
      const bool any = before[k].matches > 0 || (after && (*after)[k].matches > 0);
      if (!any && !is_edge[k]) continue;
      PairReport pair;
      pair.a = candidates_[k][0];
      pair.b = candidates_[k][1];
      pair.overlap = overlap(k, at_initial[k].matches);
      pair.edge = is_edge[k];
      pair.before = summarize(before[k].residuals);
      all_before.insert(all_before.end(), before[k].residuals.begin(), before[k].residuals.end());
      if (after) {
        pair.after = summarize((*after)[k].residuals);
        all_after.insert(all_after.end(), (*after)[k].residuals.begin(), (*after)[k].residuals.end());
      }
      result.pairs.push_back(pair);
    }
    result.before = summarize(std::move(all_before));
    if (after) result.after = summarize(std::move(all_after));
  }

  const std::vector<Pose>& poses() const { return poses_; }
  const ScanData& data(std::size_t i) const { return data_[i]; }

 private:
  const AlignOptions& opts_;
  double cos_normal_;
  std::vector<ScanData> data_;
  std::vector<Pose> poses_;
  Vec3 center_ = Vec3::Zero();
  std::vector<std::array<int, 2>> candidates_;  // every pair (a < b)
  // Per candidate pair and direction (a to b, b to a): each sample's last nearest point.
  mutable std::vector<std::array<std::vector<std::uint32_t>, 2>> hints_;
  std::vector<std::size_t> edges_;  // indices into candidates_
  std::vector<bool> fixed_;
  std::vector<int> unknown_;  // first unknown of each scan, -1 if fixed
  int unknowns_ = 0;
};

}  // namespace

AlignResult measure_alignment(std::span<const scan::AlignedScan> scans, std::span<const scan::RigidTransform> poses,
                              const AlignOptions& opts) {
  validate(scans, opts);
  if (poses.size() != scans.size())
    throw InputError(fmt::format("align: {} poses for {} scans", poses.size(), scans.size()));
  const auto start = std::chrono::steady_clock::now();
  AlignResult result;
  tbb::task_arena(arena_threads(opts.threads)).execute([&] {
    Aligner aligner(scans, poses, opts);
    const std::vector<PairStats> at_initial = aligner.measure(opts.initial_distance_m);
    aligner.build_graph(at_initial, result);
    aligner.report_pairs(aligner.measure(opts.residual_distance_m), nullptr, at_initial, result);
  });
  result.poses.assign(poses.begin(), poses.end());
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

AlignResult align_scans(std::span<const scan::AlignedScan> scans, const AlignOptions& opts) {
  validate(scans, opts);
  const auto start = std::chrono::steady_clock::now();
  std::vector<scan::RigidTransform> initial;
  for (const scan::AlignedScan& s : scans) initial.push_back(s.to_world);
  AlignResult result;
  tbb::task_arena(arena_threads(opts.threads)).execute([&] {
    Aligner aligner(scans, initial, opts);
    if (opts.progress) opts.progress("align", 0.0);
    const std::vector<PairStats> at_initial = aligner.measure(opts.initial_distance_m);
    aligner.build_graph(at_initial, result);
    const std::vector<PairStats> before = aligner.measure(opts.residual_distance_m);

    int stages = 1;
    for (double d = opts.initial_distance_m; d > opts.final_distance_m * (1 + 1e-9); d /= 2) ++stages;
    double distance = opts.initial_distance_m;
    for (int stage = 0; stage < stages; ++stage) {
      // Stages before the last only need to bring every scan well within
      // the next stage's distance; the last one converges to tolerance_m.
      const bool last = stage + 1 == stages;
      const double tolerance = last ? opts.tolerance_m : std::max(opts.tolerance_m, 0.02 * distance);
      // A stage also ends when the last step lowered the cost by less than
      // kStall of it: on a surface with an exact symmetry (a torus, a
      // sphere) scans keep sliding along it at no cost, and would otherwise
      // run to the iteration cap.
      constexpr double kStall = 1e-4;
      double previous_cost = -1;
      for (int it = 0; it < opts.max_iterations_per_stage; ++it) {
        ++result.iterations;
        const Aligner::Step step = aligner.iterate(distance);
        if (step.moved < tolerance) break;
        if (previous_cost >= 0 && previous_cost - step.cost < kStall * previous_cost) break;
        previous_cost = step.cost;
      }
      if (opts.progress) opts.progress("align", static_cast<double>(stage + 1) / stages);
      distance = std::max(opts.final_distance_m, distance / 2);
    }
    const std::vector<PairStats> after = aligner.measure(opts.residual_distance_m);
    aligner.report_pairs(before, &after, at_initial, result);

    // The refined poses are kept only if they bring the scans closer
    // together: on exact poses (synthetic scans) the residual is at the
    // floor already, and the steps only slide scans along flat or symmetric
    // surfaces, which no residual sees but the caps and the planes do.
    result.kept_given = !(result.after.median_m < result.before.median_m);
    if (result.kept_given) {
      result.after = result.before;
      for (PairReport& pair : result.pairs) pair.after = pair.before;
    }
    for (std::size_t i = 0; i < scans.size(); ++i) {
      const Pose old_pose = pose_of(initial[i]);
      const Pose& new_pose = result.kept_given ? old_pose : aligner.poses()[i];
      ScanReport& s = result.scans[i];
      s.moved_m = (new_pose.apply(aligner.data(i).centroid) - old_pose.apply(aligner.data(i).centroid)).norm();
      const Eigen::AngleAxisd change(new_pose.rotation * old_pose.rotation.transpose());
      s.rotated_deg = std::abs(change.angle()) * 180.0 / kPi;
      // A scan that did not move keeps its pose exactly as read.
      result.poses.push_back(s.moved_m == 0 && s.rotated_deg == 0 ? initial[i] : transform_of(new_pose));
    }
  });
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace holefill::align
