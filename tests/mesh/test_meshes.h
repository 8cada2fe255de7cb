#pragma once
// Hand-made meshes with known topology for the topology and fan-fill tests.
// All closed meshes are oriented consistently (outward by the right-hand
// rule unless said).
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/core.h"

namespace holefill::mesh::testing {

Mesh tetrahedron();  // V 4, E 6, F 4, genus 0
Mesh cube();         // V 8, E 18, F 12, genus 0
// Torus as a periodic grid of nu x nv quads, two triangles each (nu, nv >= 3):
// V nu*nv, F 2*nu*nv, genus 1. Quad (i, j) spans grid vertices i..i+1, j..j+1;
// its triangles are faces 2*(j*nu+i) and 2*(j*nu+i)+1, both containing the
// quad's corners (i, j) and (i+1, j+1).
Mesh torus(int nu, int nv, Vec3f centre = {});
// Two tori of nu x nv joined by a four-quad tube (connected sum): genus 2.
Mesh double_torus(int nu, int nv);
// A regular n-gon triangulated as a fan around its centre: one boundary loop.
Mesh disk(int n);
// A ring of n x rings quads: two boundary loops, genus 0.
Mesh annulus(int n, int rings);
// Two triangles sharing only vertex 0.
Mesh bowtie();
// Three triangles sharing the edge (0, 1).
Mesh three_faces_on_edge();

// The union of two meshes (b's indices shifted).
Mesh merged(const Mesh& a, const Mesh& b);
// The mesh without the listed faces (indices into a.triangles, any order).
Mesh without_faces(const Mesh& a, std::span<const std::size_t> faces);
// Every face index of the quad (i, j) of torus(nu, nv, ...).
std::array<std::size_t, 2> torus_quad_faces(int nu, int i, int j);

// True when every edge in two faces is traversed in opposite directions by
// them (a consistently oriented surface).
bool is_consistently_oriented(const Mesh& mesh);

}  // namespace holefill::mesh::testing
