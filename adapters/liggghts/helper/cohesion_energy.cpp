// SPDX-License-Identifier: GPL-3.0-or-later
//
// The energy of LIGGGHTS' cohesion sjkr in a contact, for the energy books (energy.cpp). The force
// is an attraction k_c A(r), A the overlap's cross-section at centre distance r
// (gipsy_liggghts/cohesion.py), so its energy is U = -k_c * integral of A from r to contact:
//
//   wall:   A = pi (R^2 - s^2), U = -k_c pi (R^2 (R - r) - (R^3 - r^3) / 3);
//   pair:   A = pi (-s^2 + (P + Q) - P Q / s^2) / 4 with P = (Ri + Rj)^2, Q = (Ri - Rj)^2,
//           U = -k_c pi / 4 [-s^3 / 3 + (P + Q) s + P Q / s] from s = r to sqrt(P).
#include "gipsy_helper.h"

namespace gipsy {

double FixGipsyCoupling::cohesion_wall(double kc, double r, double ri) {
  if (kc == 0.0 || r >= ri) return 0.0;
  return -kc * M_PI * (ri * ri * (ri - r) - (ri * ri * ri - r * r * r) / 3.0);
}

double FixGipsyCoupling::cohesion_pair(double kc, double r, double ri, double rj) {
  const double rsum = ri + rj;
  if (kc == 0.0 || r >= rsum || r <= 0.0) return 0.0;
  const double P = rsum * rsum, Q = (ri - rj) * (ri - rj);
  auto prim = [&](double s) { return -s * s * s / 3.0 + (P + Q) * s + P * Q / s; };
  return -kc * M_PI / 4.0 * (prim(rsum) - prim(r));
}

}  // namespace gipsy

using namespace gipsy;

extern "C" {

// The cohesion energy densities k_c by type pair, (ntypes + 1)^2 row-major (row/column 0 unused),
// after gh_energy_setup; without this call the books hold no cohesion energy.
void gh_energy_cohesion(void *fixp, int ntypes, const double *kc) {
  FixGipsyCoupling *fix = as_fix(fixp);
  fix->cohesion_coef.assign(kc, kc + size_t(ntypes + 1) * (ntypes + 1));
}

}  // extern "C"
