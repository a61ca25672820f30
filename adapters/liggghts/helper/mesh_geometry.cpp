// SPDX-License-Identifier: GPL-3.0-or-later
//
// The element geometry of a moving LIGGGHTS triangle mesh (MultiNodeMesh::updateCenterRbound and
// SurfaceMesh::recalcLocalSurfProperties / recalcGhostSurfProperties): centres, bounding radii,
// edge vectors, lengths and normals, surface normals, areas, accumulated areas, obtuse-angle
// indices and the mesh's areas, for the local and ghost elements, from the nodes LIGGGHTS holds
// or, for a shell, from the shell's nodes, written into the mesh in the same pass.
//
// The same formulas in the same order of operations as LIGGGHTS', so the same bits, computed 8
// elements at a time on arrays laid out by component, which the compiler turns into packed
// divisions, roots and products (4 lanes with AVX2, 2 without: a clone for each, picked when the
// library loads). A packed IEEE operation rounds each lane as its scalar form does, and nothing is
// reordered or contracted (no -ffast-math, no FMA), so the lanes give the scalar loop's bits. The
// bounding radius takes one root of the largest squared distance (a correctly rounded root is
// monotone: the largest of the three roots). gh_shell_geometry_check compares with LIGGGHTS.
#include "gipsy_helper.h"

namespace gipsy {

namespace {

constexpr int kBlock = 8;

struct Block {
  double x[3][3][kBlock];  // node j, component k, element i
  double c[3][kBlock], rb[kBlock], ev[3][3][kBlock], el[3][kBlock], sn[3][kBlock], en[3][3][kBlock];
  double area[kBlock];
  int obtuse[kBlock];
};

__attribute__((target_clones("avx2", "default"))) void block_geometry(Block &b) {
  for (int k = 0; k < 3; k++)
    for (int i = 0; i < kBlock; i++) b.c[k][i] = (b.x[0][k][i] + b.x[1][k][i] + b.x[2][k][i]) / 3.0;
  double rb2[kBlock];
  for (int i = 0; i < kBlock; i++) rb2[i] = 0.0;
  for (int j = 0; j < 3; j++) {
    const int jn = (j + 1) % 3;
    for (int i = 0; i < kBlock; i++) {
      const double d0 = b.c[0][i] - b.x[j][0][i], d1 = b.c[1][i] - b.x[j][1][i], d2 = b.c[2][i] - b.x[j][2][i];
      const double r = d0 * d0 + d1 * d1 + d2 * d2;
      rb2[i] = rb2[i] < r ? r : rb2[i];  // std::max
      const double e0 = b.x[jn][0][i] - b.x[j][0][i], e1 = b.x[jn][1][i] - b.x[j][1][i];
      const double e2 = b.x[jn][2][i] - b.x[j][2][i];
      const double l = std::sqrt(e0 * e0 + e1 * e1 + e2 * e2);
      b.el[j][i] = l;
      b.ev[j][0][i] = e0 / l;
      b.ev[j][1][i] = e1 / l;
      b.ev[j][2][i] = e2 / l;
    }
  }
  for (int i = 0; i < kBlock; i++) {
    b.rb[i] = std::sqrt(rb2[i]);
    const double *a0 = &b.ev[0][0][i], *a1 = &b.ev[0][1][i], *a2 = &b.ev[0][2][i];
    const double *c0 = &b.ev[1][0][i], *c1 = &b.ev[1][1][i], *c2 = &b.ev[1][2][i];
    const double n0 = *a1 * *c2 - *a2 * *c1, n1 = *a2 * *c0 - *a0 * *c2, n2 = *a0 * *c1 - *a1 * *c0;
    const double mag = std::sqrt(n0 * n0 + n1 * n1 + n2 * n2);
    b.sn[0][i] = n0 / mag;
    b.sn[1][i] = n1 / mag;
    b.sn[2][i] = n2 / mag;
    b.area[i] = 0.5 * mag * b.el[0][i] * b.el[1][i];
  }
  for (int j = 0; j < 3; j++) {
    for (int i = 0; i < kBlock; i++) {
      const double a0 = b.ev[j][0][i], a1 = b.ev[j][1][i], a2 = b.ev[j][2][i];
      const double s0 = b.sn[0][i], s1 = b.sn[1][i], s2 = b.sn[2][i];
      const double m0 = a1 * s2 - a2 * s1, m1 = a2 * s0 - a0 * s2, m2 = a0 * s1 - a1 * s0;
      const double l = std::sqrt(m0 * m0 + m1 * m1 + m2 * m2);
      b.en[j][0][i] = m0 / l;
      b.en[j][1][i] = m1 / l;
      b.en[j][2][i] = m2 / l;
    }
  }
  // SurfaceMesh::calcObtuseAngleIndex is called for nodes 0, 1, 2 and each call overwrites the
  // index, so the last node decides; reproduced as is
  for (int i = 0; i < kBlock; i++) {
    const double d = b.ev[2][0][i] * b.ev[1][0][i] + b.ev[2][1][i] * b.ev[1][1][i] + b.ev[2][2][i] * b.ev[1][2][i];
    b.obtuse[i] = d > 0.0 ? 2 : -1;
  }
}

}  // namespace

// Non-degenerate triangles only (the spec refuses degenerate ones). With a shell, its nodes and
// nodal velocities are first written into the elements in the same pass (from sh.x, sh.v by the
// element ids), and the bounding box of the local elements' nodes is extended (reset before).
void FixGipsyCoupling::fast_geometry(TriMesh *m, const Shell *sh) {
  const int nlocal = m->sizeLocal(), nall = nlocal + m->sizeGhost();
  double ***node = m->node_.begin();
  double **center = m->center_.begin();
  double *rbound = m->rBound_.begin();
  double ***ev = m->edgeVec_.begin(), ***en = m->edgeNorm_.begin();
  double **el = m->edgeLen_.begin(), **sn = m->surfaceNorm_.begin();
  double *area = m->area_.begin(), *acc = m->areaAcc_.begin();
  int *obtuse = m->obtuseAngleIndex_.begin();
  MultiVectorContainer<double, 3, 3> *vc =
      sh ? m->prop().getElementProperty<MultiVectorContainer<double, 3, 3>>("v") : nullptr;
  double ***vel = vc ? vc->begin() : nullptr;
  BoundingBox &box = m->bbox_;
  Block b;
  double own = 0.0, ghost = 0.0;
  for (int base = 0; base < nall; base += kBlock) {
    const int nb = std::min(kBlock, nall - base);
    for (int i = 0; i < nb; i++) {
      const int e = base + i;
      if (sh) {
        const int *n = &sh->tri[3 * m->id(e)];
        for (int j = 0; j < 3; j++) {
          const double *p = &sh->x[3 * n[j]];
          double *q = node[e][j];
          q[0] = b.x[j][0][i] = p[0];
          q[1] = b.x[j][1][i] = p[1];
          q[2] = b.x[j][2][i] = p[2];
          if (vel) {
            const double *w = &sh->v[3 * n[j]];
            double *u = vel[e][j];
            u[0] = w[0]; u[1] = w[1]; u[2] = w[2];
          }
          if (e < nlocal) box.extendToContain(q);
        }
      } else {
        double **x = node[e];
        for (int j = 0; j < 3; j++)
          for (int k = 0; k < 3; k++) b.x[j][k][i] = x[j][k];
      }
    }
    for (int i = nb; i < kBlock; i++)  // a short block repeats its first element
      for (int j = 0; j < 3; j++)
        for (int k = 0; k < 3; k++) b.x[j][k][i] = b.x[j][k][0];
    block_geometry(b);
    for (int i = 0; i < nb; i++) {
      const int e = base + i;
      for (int k = 0; k < 3; k++) {
        center[e][k] = b.c[k][i];
        sn[e][k] = b.sn[k][i];
      }
      rbound[e] = b.rb[i];
      for (int j = 0; j < 3; j++) {
        el[e][j] = b.el[j][i];
        for (int k = 0; k < 3; k++) {
          ev[e][j][k] = b.ev[j][k][i];
          en[e][j][k] = b.en[j][k][i];
        }
      }
      obtuse[e] = b.obtuse[i];
      area[e] = b.area[i];
      acc[e] = area[e] + (e > 0 ? acc[e - 1] : 0.0);
      (e < nlocal ? own : ghost) += area[e];
    }
  }
  m->areaMesh_(1) = own;
  m->areaMesh_(2) = ghost;
  MPI_Allreduce(&own, &m->areaMesh_(0), 1, MPI_DOUBLE, MPI_SUM, world);
}

}  // namespace gipsy
