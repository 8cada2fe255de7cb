#include "mesh/test_meshes.h"

#include <cmath>
#include <map>
#include <numbers>
#include <utility>
#include <vector>

namespace holefill::mesh::testing {
namespace {

void add_quad(Mesh& m, std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
  m.triangles.push_back({a, b, c});
  m.triangles.push_back({a, c, d});
}

}  // namespace

Mesh tetrahedron() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

Mesh cube() {
  Mesh m;
  for (int i = 0; i < 8; ++i) m.positions.push_back({float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1)});
  add_quad(m, 0, 2, 3, 1);  // z = 0, normal -z
  add_quad(m, 4, 5, 7, 6);  // z = 1
  add_quad(m, 0, 1, 5, 4);  // y = 0
  add_quad(m, 2, 6, 7, 3);  // y = 1
  add_quad(m, 0, 4, 6, 2);  // x = 0
  add_quad(m, 1, 3, 7, 5);  // x = 1
  return m;
}

Mesh torus(int nu, int nv, Vec3f centre) {
  Mesh m;
  const float big = 2.0f, small = 0.7f;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double u = 2 * std::numbers::pi * i / nu, v = 2 * std::numbers::pi * j / nv;
      const double rho = big + small * std::cos(v);
      m.positions.push_back(centre +
                            Vec3f{float(rho * std::cos(u)), float(rho * std::sin(u)), float(small * std::sin(v))});
    }
  auto id = [&](int i, int j) { return std::uint32_t(((j + nv) % nv) * nu + (i + nu) % nu); };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) add_quad(m, id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
  return m;
}

std::array<std::size_t, 2> torus_quad_faces(int nu, int i, int j) {
  const std::size_t q = std::size_t(j) * nu + i;
  return {2 * q, 2 * q + 1};
}

Mesh double_torus(int nu, int nv) {
  const Mesh a = torus(nu, nv), b = torus(nu, nv, {10, 0, 0});
  const auto qa = torus_quad_faces(nu, 0, 0);
  const Mesh a_open = without_faces(a, qa), b_open = without_faces(b, qa);
  Mesh m = merged(a_open, b_open);
  const std::uint32_t off = std::uint32_t(a.vertex_count());
  // Hole corners, counter-clockwise like the removed quad (i, j) -> (i+1, j)
  // -> (i+1, j+1) -> (i, j+1). The tube walks the second hole backwards so
  // that both rims are traversed against their surrounding faces.
  const std::uint32_t p[4] = {0, 1, std::uint32_t(nu + 1), std::uint32_t(nu)};
  for (int i = 0; i < 4; ++i) {
    const std::uint32_t q0 = off + p[(4 - i) % 4], q1 = off + p[(4 - i - 1) % 4];
    add_quad(m, p[i], p[(i + 1) % 4], q1, q0);
  }
  return m;
}

Mesh disk(int n) {
  Mesh m;
  m.positions.push_back({0, 0, 0});
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    m.positions.push_back({float(std::cos(a)), float(std::sin(a)), 0});
  }
  for (int i = 0; i < n; ++i) m.triangles.push_back({0, std::uint32_t(1 + i), std::uint32_t(1 + (i + 1) % n)});
  return m;
}

Mesh annulus(int n, int rings) {
  Mesh m;
  for (int k = 0; k <= rings; ++k)
    for (int i = 0; i < n; ++i) {
      const double a = 2 * std::numbers::pi * i / n, r = 1.0 + k;
      m.positions.push_back({float(r * std::cos(a)), float(r * std::sin(a)), 0});
    }
  auto id = [&](int i, int k) { return std::uint32_t(k * n + (i % n)); };
  for (int k = 0; k < rings; ++k)
    for (int i = 0; i < n; ++i) add_quad(m, id(i, k), id(i + 1, k), id(i + 1, k + 1), id(i, k + 1));
  return m;
}

Mesh bowtie() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, -0.5f, 0}, {1, 0.5f, 0}, {-1, 0.5f, 0}, {-1, -0.5f, 0}};
  m.triangles = {{0, 1, 2}, {0, 3, 4}};
  return m;
}

Mesh three_faces_on_edge() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0}, {0.5f, 0, 1}};
  m.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  return m;
}

Mesh merged(const Mesh& a, const Mesh& b) {
  Mesh m = a;
  const auto off = std::uint32_t(a.vertex_count());
  m.positions.insert(m.positions.end(), b.positions.begin(), b.positions.end());
  for (auto t : b.triangles) m.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
  return m;
}

Mesh without_faces(const Mesh& a, std::span<const std::size_t> faces) {
  std::vector<std::uint8_t> drop(a.face_count(), 0);
  for (std::size_t f : faces) drop.at(f) = 1;
  Mesh m;
  m.positions = a.positions;
  for (std::size_t f = 0; f < a.face_count(); ++f)
    if (!drop[f]) m.triangles.push_back(a.triangles[f]);
  return m;
}

bool is_consistently_oriented(const Mesh& mesh) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  for (const auto& [e, n] : directed) {
    if (n > 1) return false;
    const auto rev = directed.find({e.second, e.first});
    if (rev != directed.end() && rev->second != 1) return false;
  }
  return true;
}

}  // namespace holefill::mesh::testing
