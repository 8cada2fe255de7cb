// RigidTransform: quaternion rotations with the Stanford .conf convention,
// p_world = R(q)^T p_scan + t.
#include <array>
#include <cmath>

#include "scan/scan.h"

namespace holefill::scan {

namespace {

using Mat3 = std::array<std::array<double, 3>, 3>;

// R(q) for q = (x, y, z, w), normalized here so that a slightly denormal
// quaternion (as written with 6 digits) still gives a rotation.
Mat3 rotation(const std::array<float, 4>& q) {
  double x = q[0], y = q[1], z = q[2], w = q[3];
  const double n = std::sqrt(x * x + y * y + z * z + w * w);
  if (n > 0) {
    x /= n;
    y /= n;
    z /= n;
    w /= n;
  } else {
    w = 1;
  }
  return {{{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
           {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
           {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}}};
}

Vec3f times(const Mat3& m, Vec3f v) {
  return {static_cast<float>(m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z),
          static_cast<float>(m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z),
          static_cast<float>(m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z)};
}

Vec3f times_transposed(const Mat3& m, Vec3f v) {
  return {static_cast<float>(m[0][0] * v.x + m[1][0] * v.y + m[2][0] * v.z),
          static_cast<float>(m[0][1] * v.x + m[1][1] * v.y + m[2][1] * v.z),
          static_cast<float>(m[0][2] * v.x + m[1][2] * v.y + m[2][2] * v.z)};
}

// The unit quaternion of a rotation matrix (Shepperd's method: pivot on the
// largest of the four squared components for accuracy).
std::array<float, 4> quaternion(const Mat3& m) {
  const double trace = m[0][0] + m[1][1] + m[2][2];
  double x, y, z, w;
  if (trace > 0) {
    const double s = 2 * std::sqrt(1 + trace);
    w = s / 4;
    x = (m[2][1] - m[1][2]) / s;
    y = (m[0][2] - m[2][0]) / s;
    z = (m[1][0] - m[0][1]) / s;
  } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
    const double s = 2 * std::sqrt(1 + m[0][0] - m[1][1] - m[2][2]);
    w = (m[2][1] - m[1][2]) / s;
    x = s / 4;
    y = (m[0][1] + m[1][0]) / s;
    z = (m[0][2] + m[2][0]) / s;
  } else if (m[1][1] > m[2][2]) {
    const double s = 2 * std::sqrt(1 + m[1][1] - m[0][0] - m[2][2]);
    w = (m[0][2] - m[2][0]) / s;
    x = (m[0][1] + m[1][0]) / s;
    y = s / 4;
    z = (m[1][2] + m[2][1]) / s;
  } else {
    const double s = 2 * std::sqrt(1 + m[2][2] - m[0][0] - m[1][1]);
    w = (m[1][0] - m[0][1]) / s;
    x = (m[0][2] + m[2][0]) / s;
    y = (m[1][2] + m[2][1]) / s;
    z = s / 4;
  }
  const double n = std::sqrt(x * x + y * y + z * z + w * w);
  return {static_cast<float>(x / n), static_cast<float>(y / n), static_cast<float>(z / n), static_cast<float>(w / n)};
}

}  // namespace

Vec3f RigidTransform::to_world(Vec3f p_scan) const { return times_transposed(rotation(q), p_scan) + t; }

Vec3f RigidTransform::to_scan(Vec3f p_world) const { return times(rotation(q), p_world - t); }

Vec3f RigidTransform::direction_to_world(Vec3f d_scan) const { return times_transposed(rotation(q), d_scan); }

Vec3f RigidTransform::direction_to_scan(Vec3f d_world) const { return times(rotation(q), d_world); }

RigidTransform transform_from_axes(Vec3f x_axis, Vec3f y_axis, Vec3f z_axis, Vec3f origin) {
  // R's rows are the scan axes in world coordinates, so R^T maps them back.
  const Mat3 r = {{{x_axis.x, x_axis.y, x_axis.z}, {y_axis.x, y_axis.y, y_axis.z}, {z_axis.x, z_axis.y, z_axis.z}}};
  return {origin, quaternion(r)};
}

RigidTransform compose(const RigidTransform& a, const RigidTransform& b) {
  // b(a(p)) = Rb^T (Ra^T p + ta) + tb = (Ra Rb)^T p + (Rb^T ta + tb).
  const Mat3 ra = rotation(a.q), rb = rotation(b.q);
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r[i][j] += ra[i][k] * rb[k][j];
  return {times_transposed(rb, a.t) + b.t, quaternion(r)};
}

}  // namespace holefill::scan
