// SPDX-License-Identifier: GPL-3.0-or-later
//
// One-sided faces. LIGGGHTS' mesh contact pushes a particle away from a triangle on whichever side
// its centre lies. A shell's faces (offset by half its thickness) must push only the particles on
// their outer side, the side the triangle's normal points to: otherwise a particle pressed deeper
// than the thickness into a thin shell (t/2 < radius) would also touch the opposite face and be
// held between the two, and with one face only, a particle from the open side could not pass.
//
// The rule: a particle's contact with a face (all triangles of one face, by its tag) is judged
// when it begins, by the side its centre is on then, and keeps that judgement until the particle
// touches no triangle of that face any more; so a particle passing through a face from behind is
// not thrown out once its centre has crossed it. A contact from behind is taken out again after
// LIGGGHTS has applied it (this fix's post_force runs after the wall fixes): its force, stored by
// store_force_contact_stress, and the torque of its tangential force (LIGGGHTS' wall formula,
// -c (n x F_t), c = (r + |delta|) / 2). A rolling-friction torque of such a contact stays. It is
// also left out of the shell's loads (current_shell).
//
// The side table is per rank, by tag: a particle that changes rank during a contact is judged
// again by its side then (only a contact from behind whose centre has crossed the face differs).
#include "gipsy_helper.h"

namespace gipsy {

namespace {
long long side_key(long long tag, int face) { return tag * 8 + face; }
}  // namespace

void FixGipsyCoupling::one_sided(Shell &sh) {
  if (sh.face.empty()) return;
  FixContactPropertyAtomWall *fc = sh.fix_mesh->meshforceContactStress();
  if (!fc) return;
  double **f = atom->f, **torque = atom->torque;
  double *radius = atom->radius;
  auto *tag = atom->tag;
  sh.side_next.clear();
  for (int i = 0; i < atom->nlocal; i++) {
    const int np = fc->n_partner(i);
    for (int j = 0; j < np; j++) {
      const int t = fc->partner(i, j);
      if (t < 0 || t >= sh.ntri || sh.face[t] < 0) continue;
      const double *h = fc->contacthistory(i, j);  // force on the particle, delta, wall velocity
      const long long key = side_key(tag[i], sh.face[t]);
      char front;
      auto known = sh.side_next.find(key);
      if (known != sh.side_next.end()) {
        front = known->second;
      } else {
        auto it = sh.side.find(key);
        if (it != sh.side.end()) {
          front = it->second;
        } else {
          double n[3];
          current_normal(sh, t, n);
          front = char(dot3(&h[3], n) >= 0.0);
        }
        sh.side_next.emplace(key, front);
      }
      if (front) continue;
      const double r = std::sqrt(dot3(&h[3], &h[3]));
      for (int k = 0; k < 3; k++) f[i][k] -= h[k];
      if (r <= 0.0 || !torque) continue;
      const double en[3] = {h[3] / r, h[4] / r, h[5] / r};
      const double fn = dot3(h, en);
      const double ft[3] = {h[0] - fn * en[0], h[1] - fn * en[1], h[2] - fn * en[2]};
      double c[3];
      cross3(en, ft, c);
      const double cr = 0.5 * (radius[i] + r);
      for (int k = 0; k < 3; k++) torque[i][k] += cr * c[k];  // minus LIGGGHTS' -cr (n x F_t)
    }
  }
  std::swap(sh.side, sh.side_next);
}

// whether atom i's contact with triangle t came from behind its face (after one_sided this step)
bool FixGipsyCoupling::behind(const Shell &sh, int i, int t) const {
  if (sh.face.empty() || sh.face[t] < 0) return false;
  auto it = sh.side.find(side_key(atom->tag[i], sh.face[t]));
  return it != sh.side.end() && !it->second;
}

}  // namespace gipsy

using namespace gipsy;

extern "C" {

// Make a shell's triangles one-sided: face[t] >= 0 is the face of triangle t (it pushes only the
// particles that came from the side of its normal), -1 two-sided. Not collective.
void gh_shell_sides(void *fixp, int is, const int *face) {
  Shell &s = as_fix(fixp)->shells[is];
  s.face.assign(face, face + s.ntri);
  s.side.clear();
}

}  // extern "C"
