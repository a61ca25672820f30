// SPDX-License-Identifier: GPL-3.0-or-later
//
// Whether a shell's new shape may change its edge/corner activity, so that LIGGGHTS' rule
// (refresh_activity, shell_mesh.cpp) is applied only when it may: a shell that bends by microns
// keeps its activity for the whole run, and the rule's loops over every triangle and node of the
// shell, at every DEM step, were most of the fix's cost after the geometry.
//
// The rule reads the shape through two kinds of angle only, each against the threshold
// theta_c = acos(curvature) of the mesh (LIGGGHTS' default 1 - 1e-5: 0.256 degrees):
//   * an inner edge is coplanar (inactive on both sides) iff psi = acos(|n_t . n_u|) <= theta_c,
//     n_t, n_u the unit normals of its two triangles;
//   * a node with an active edge has an active corner unless two of its edge directions d_a, d_b
//     are colinear: chi = acos(|d_a . d_b|) < theta_c.
// At a refresh (keep_activity_reference) the shape is kept with the margins
//   m_e = min over inner edges |psi - theta_c|,  m_c = min over the pairs of directions of the
//   nodes with an active edge |chi - theta_c|
// (atan2 of the cross and dot products, accurate at small angles). Since then, let alpha be the
// largest rotation of a triangle's normal (alpha = 2 asin(|n - n_ref| / 2)) and beta the largest
// rotation of an edge's direction (an edge e_ref + de with |de| <= s |e_ref| turns by at most
// asin(s), s < 1). Angles between directions obey the triangle inequality, and min(a, pi - a) is
// 1-Lipschitz, so psi moves by at most 2 alpha and chi by at most 2 beta: while
//     2 alpha + slack < m_e   and   2 beta + slack < m_c
// no edge's and no corner's test can change side, and the activity is the one a refresh would
// give, bit for bit (it is a function of those sides and of the topology only). slack = 1e-9 rad
// covers the rounding of the angles and of the rule's own dot products (about 1e-13 rad at the
// threshold) by four orders of magnitude. Otherwise the rule is applied and the shape kept anew.
//
// The test costs one pass over 1/p of the triangles on each of p ranks, with no root or division
// per element, and an Allreduce of two numbers; the rule, when it runs, makes passes over all
// triangles (a root and divisions each), edges and each node's pairs of directions (roots,
// divisions and up to 64 x 63 / 2 dot products per node) on every rank, as before: the helper's
// activity arrays are global, and the ranks' ghost elements change with the particles.
#include "gipsy_helper.h"

namespace gipsy {

namespace {
const double kSlack = 1e-9;  // [rad], see above

double angle_between_lines(const double *a, const double *b) {  // acos(|a . b| / |a| |b|), in [0, pi/2]
  double c[3];
  cross3(a, b, c);
  return std::atan2(std::sqrt(dot3(c, c)), std::fabs(dot3(a, b)));
}
}  // namespace

// Whether the current shape may have changed the activity since the last refresh (true before
// the first; collective). One pass over this rank's share of the triangles, with no root or
// division per element: for triangle t with N = (x1 - x0) x (x2 - x0),
// |n - n_ref| <= 2 |N - N_ref| / |N_ref| (for vectors a, b: |a/|a| - b/|b|| <= 2 |a - b| / |b|),
// so alpha <= 2 asin(max_t |N - N_ref| / |N_ref|); and an edge (p, q) changed by u_q - u_p.
bool FixGipsyCoupling::activity_may_change(Shell &sh) {
  if (sh.act_x.empty() || always_refresh) return true;
  const double *x = sh.x.data(), *xr = sh.act_x.data();
  const double *cr = sh.act_cross.data(), *ic = sh.act_inv_cross2.data(), *il = sh.act_inv_len2.data();
  // this rank's share of the triangles; the two largest values are then taken over the ranks,
  // so that every rank decides alike
  const int lo = int((long long)sh.ntri * comm->me / comm->nprocs);
  const int hi = int((long long)sh.ntri * (comm->me + 1) / comm->nprocs);
  double worst[2] = {0.0, 0.0};  // largest |N - N_ref|^2 / |N_ref|^2, largest |de|^2 / |e_ref|^2
  for (int t = lo; t < hi; t++) {
    const int *n = &sh.tri[3 * t];
    const double *p0 = &x[3 * n[0]], *p1 = &x[3 * n[1]], *p2 = &x[3 * n[2]];
    double e1[3], e2[3], nn[3], d[3], u[3][3];
    sub3(p1, p0, e1);
    sub3(p2, p0, e2);
    cross3(e1, e2, nn);
    sub3(nn, &cr[3 * t], d);
    worst[0] = std::max(worst[0], dot3(d, d) * ic[t]);
    for (int j = 0; j < 3; j++) sub3(&x[3 * n[j]], &xr[3 * n[j]], u[j]);  // displacements
    for (int j = 0; j < 3; j++) {
      sub3(u[(j + 1) % 3], u[j], d);
      worst[1] = std::max(worst[1], dot3(d, d) * il[3 * t + j]);
    }
  }
  MPI_Allreduce(MPI_IN_PLACE, worst, 2, MPI_DOUBLE, MPI_MAX, world);
  const double dn2 = worst[0], de2 = worst[1];
  const double alpha = dn2 < 1.0 ? 2.0 * std::asin(std::sqrt(dn2)) : M_PI;
  const double beta = de2 < 1.0 ? std::asin(std::sqrt(de2)) : M_PI;
  return 2.0 * alpha + kSlack >= sh.act_edge_margin || 2.0 * beta + kSlack >= sh.act_corner_margin;
}

// After a refresh (sh.normal: this shape's normals): keep the shape and the margins of its angles
// to the threshold (see above).
void FixGipsyCoupling::keep_activity_reference(Shell &sh) {
  const double theta_c = std::acos(std::min(1.0, sh.mesh->curvature_));
  const double *x = sh.x.data();
  sh.act_x = sh.x;
  sh.act_cross.resize(3 * size_t(sh.ntri));
  sh.act_inv_cross2.resize(sh.ntri);
  sh.act_inv_len2.resize(3 * size_t(sh.ntri));
  double me = HUGE_VAL, mc = HUGE_VAL;
  for (int t = 0; t < sh.ntri; t++) {
    const int *n = &sh.tri[3 * t];
    double e1[3], e2[3];
    sub3(&x[3 * n[1]], &x[3 * n[0]], e1);
    sub3(&x[3 * n[2]], &x[3 * n[0]], e2);
    cross3(e1, e2, &sh.act_cross[3 * t]);
    sh.act_inv_cross2[t] = 1.0 / dot3(&sh.act_cross[3 * t], &sh.act_cross[3 * t]);
    for (int j = 0; j < 3; j++) {
      double d[3];
      sub3(&x[3 * n[(j + 1) % 3]], &x[3 * n[j]], d);
      sh.act_inv_len2[3 * t + j] = 1.0 / dot3(d, d);
      const int u = sh.neigh_tri[3 * t + j];
      if (u < 0 || u < t) continue;  // the pairs the rule judges
      me = std::min(me, std::fabs(angle_between_lines(&sh.normal[3 * t], &sh.normal[3 * u]) - theta_c));
    }
  }
  for (int g = 0; g < sh.nnodes; g++) {
    bool any_active = false;  // as the rule: an active edge at g
    for (const auto &tj : sh.node_elems[g])
      if (sh.edge_active[3 * tj.first + tj.second] || sh.edge_active[3 * tj.first + (tj.second + 2) % 3])
        any_active = true;
    if (!any_active) continue;
    const auto &nb = sh.node_nbrs[g];
    const int ne = std::min(int(nb.size()), 64);
    for (int a = 0; a < ne; a++) {
      double da[3];
      sub3(&x[3 * nb[a]], &x[3 * g], da);
      for (int b = a + 1; b < ne; b++) {
        double db[3];
        sub3(&x[3 * nb[b]], &x[3 * g], db);
        mc = std::min(mc, std::fabs(angle_between_lines(da, db) - theta_c));
      }
    }
  }
  sh.act_edge_margin = me;
  sh.act_corner_margin = mc;
  sh.refreshes++;
}

}  // namespace gipsy

using namespace gipsy;

extern "C" {

// Refresh edge/corner activity at every update (1: the rule without the test, for tests and
// benchmarks) or only when the shape may have changed it (0, the default).
void gh_fix_activity_always(void *fixp, int always) { as_fix(fixp)->always_refresh = always != 0; }

// A shell's activity as the helper holds it (global, the same on every rank; not collective):
// edge[3 t + j], corner[3 t + j] (0/1) for triangle t's edge (j, j+1) and corner j, and
// out = [refreshes done, edge margin, corner margin] (margins in rad, see above). The arrays hold
// 3 ntri ints; out[0] = -1 (nothing written) if shell is or ntri is not the helper's.
void gh_shell_activity(void *fixp, int is, int ntri, int *edge, int *corner, double *out) {
  const auto &shells = as_fix(fixp)->shells;
  if (is < 0 || size_t(is) >= shells.size() || ntri != shells[is].ntri) {
    out[0] = -1.0;
    return;
  }
  const Shell &s = shells[is];
  for (int k = 0; k < 3 * s.ntri; k++) {
    edge[k] = s.edge_active[k];
    corner[k] = s.corner_active[k];
  }
  out[0] = double(s.refreshes);
  out[1] = s.act_edge_margin;
  out[2] = s.act_corner_margin;
}

}  // extern "C"
