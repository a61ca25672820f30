// SPDX-License-Identifier: GPL-3.0-or-later
//
// Belts on shells (gipsy_liggghts/belts.py). The helper writes a shell's nodal velocities into the
// mesh property "v" at every update (shell_mesh.cpp), which replaces what LIGGGHTS' surface_vel
// would have set; so the belt is added here, after the update, by LIGGGHTS' own rule
// (FixMeshSurface::setVel): each triangle's nodes get v_s minus its part along the triangle's
// current normal, rescaled to |v_s|, on top of the nodal velocity of the shell's motion.
#include "gipsy_helper.h"

namespace gipsy {

void FixGipsyCoupling::add_belt(Shell &sh) {
  TriMesh *m = sh.mesh;
  MultiVectorContainer<double, 3, 3> *vc = m->prop().getElementProperty<MultiVectorContainer<double, 3, 3>>("v");
  if (!vc) return;
  double ***vel = vc->begin();
  const int nall = m->sizeLocal() + m->sizeGhost();
  const double speed = std::sqrt(dot3(sh.belt, sh.belt));
  for (int e = 0; e < nall; e++) {
    const double *n = m->surfaceNorm_(e);
    const double vn = dot3(sh.belt, n);
    double t[3] = {sh.belt[0] - vn * n[0], sh.belt[1] - vn * n[1], sh.belt[2] - vn * n[2]};
    const double mag = std::sqrt(dot3(t, t));
    if (mag <= 0.0) continue;
    for (int k = 0; k < 3; k++) t[k] *= speed / mag;
    for (int j = 0; j < 3; j++)
      for (int k = 0; k < 3; k++) vel[e][j][k] += t[k];
  }
}

// The power the shells' belts put into this rank's particles [W]: F . t over their contacts (F on
// the particle, t the belt velocity of the contact's triangle at its current normal), for the
// energy books' moving-wall work. The shell's own motion is booked as the shell's interface work
// (energy.cpp), so only the belt's part is added here; contacts from behind a face are left out
// as in the shell's loads.
double FixGipsyCoupling::belt_power() {
  double p = 0.0;
  for (Shell &sh : shells) {
    if (!sh.has_belt) continue;
    FixContactPropertyAtomWall *fc = sh.fix_mesh->meshforceContactStress();
    if (!fc) continue;
    const double speed = std::sqrt(dot3(sh.belt, sh.belt));
    for (int i = 0; i < atom->nlocal; i++) {
      const int np = fc->n_partner(i);
      for (int j = 0; j < np; j++) {
        const int t = fc->partner(i, j);
        if (t < 0 || t >= sh.ntri || behind(sh, i, t)) continue;
        double n[3];
        current_normal(sh, t, n);
        const double vn = dot3(sh.belt, n);
        double v[3] = {sh.belt[0] - vn * n[0], sh.belt[1] - vn * n[1], sh.belt[2] - vn * n[2]};
        const double mag = std::sqrt(dot3(v, v));
        if (mag <= 0.0) continue;
        p += dot3(fc->contacthistory(i, j), v) * speed / mag;
      }
    }
  }
  return p;
}

}  // namespace gipsy

using namespace gipsy;

extern "C" {

// Give shell is a belt of surface velocity v[3] [m/s] (before its first update).
void gh_shell_belt(void *fixp, int is, const double *v) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Shell &s = fix->shells[is];
  for (int k = 0; k < 3; k++) s.belt[k] = v[k];
  s.has_belt = v[0] != 0.0 || v[1] != 0.0 || v[2] != 0.0;
}

// Per-element nodal velocities "v" as LIGGGHTS holds them (motion and belt), gathered by element
// id into out[9 * ntri] (collective; a test of the belt's rule at the current shape).
void gh_shell_mesh_velocity(void *fixp, int is, double *out) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Shell &s = fix->shells[is];
  TriMesh *m = s.mesh;
  std::vector<double> buf(9 * s.ntri, 0.0);
  MultiVectorContainer<double, 3, 3> *vc = m->prop().getElementProperty<MultiVectorContainer<double, 3, 3>>("v");
  if (vc) {
    double ***vel = vc->begin();
    for (int e = 0; e < m->sizeLocal(); e++) {
      const int t = m->id(e);
      for (int j = 0; j < 3; j++)
        for (int k = 0; k < 3; k++) buf[9 * t + 3 * j + k] = vel[e][j][k];
    }
  }
  MPI_Allreduce(buf.data(), out, 9 * s.ntri, MPI_DOUBLE, MPI_SUM, fix->world);
}

}  // extern "C"
