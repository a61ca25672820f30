// SPDX-License-Identifier: GPL-3.0-or-later
//
// The DEM's books of the energy audit (gipsy_cosim/energy.py):
//
//   * the elastic energy stored in the contacts now, from LIGGGHTS' own contact lists: the pair
//     neighbour list (particle-particle and particle-beam sphere) and, for walls (primitive planes,
//     STL and plane meshes, shells), the per-contact data of store_force_contact_stress (force on
//     the particle, the vector between the centre and the contact point, the wall's velocity).
//     Hertz: F = k delta^(3/2) with k = 4/3 Y* sqrt(R*), so U = 2/5 F delta = 8/15 Y* sqrt(R*)
//     delta^(5/2); penalty (hooke/stiffness): U = 1/2 k_n delta^2. The coefficients 8/15 Y* and
//     1/2 k_n come from Python by type pair; which law a contact follows by its source (the pair
//     style, each wall/gran fix). With newton off a pair with a ghost is in the lists of both
//     ranks: it counts 1/2 on each.
//   * at every step, the power of the contact forces on the particles, P = sum (f - m g - f_drag)
//     . v + torque . omega (f: the total force LIGGGHTS applies, gravity from fix gravity and the
//     drag this fix added taken out again), the power of the drag, and the power the moving walls
//     put in, sum F . v_wall over their contacts (F on the particle; shells excepted: their work is
//     booked as the shell's interface work). Each is summed with the trapezoidal rule over the DEM
//     steps, the rule under which velocity Verlet's kinetic energy change is the work of its
//     forces (up to terms that telescope); each rank sums its own atoms, so atoms changing rank
//     are counted once.
#include "gipsy_helper.h"

namespace gipsy {

namespace {

double stored_energy(int model, double hertz, double penalty, double reff, double delta) {
  if (delta <= 0.0) return 0.0;
  if (model == 1) return hertz * std::sqrt(reff) * delta * delta * std::sqrt(delta);
  if (model == 2) return penalty * delta * delta;
  return 0.0;
}

}  // namespace

// Powers now: contact forces on the particles, drag, moving walls (this rank's atoms) [W].
void FixGipsyCoupling::energy_powers(double *p) {
  p[0] = p[1] = p[2] = 0.0;
  const int nlocal = atom->nlocal;
  const bool drag = drag_force.size() == size_t(3 * nlocal);
  if (nlocal > 0) {
    // LIGGGHTS' per-atom 3-vectors are contiguous blocks (memory->create): one base pointer each
    // instead of a row pointer per atom. The sums are the same, term by term (x - 0.0 is x: the
    // loop without drag leaves that term out).
    const double *f = atom->f[0], *v = atom->v[0], *tq = atom->torque[0], *om = atom->omega[0];
    const double *rmass = atom->rmass;
    const int *mask = atom->mask;
    const int bit = energy_groupbit;
    const double g0 = gravity[0], g1 = gravity[1], g2 = gravity[2];
    double p0 = 0.0, p1 = 0.0;
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & bit)) continue;
      const int j = 3 * i;
      const double m = rmass[i];
      double fc0 = f[j] - m * g0, fc1 = f[j + 1] - m * g1, fc2 = f[j + 2] - m * g2;
      if (drag) {
        fc0 -= drag_force[j];
        fc1 -= drag_force[j + 1];
        fc2 -= drag_force[j + 2];
      }
      p0 += (fc0 * v[j] + fc1 * v[j + 1] + fc2 * v[j + 2]) + (tq[j] * om[j] + tq[j + 1] * om[j + 1] + tq[j + 2] * om[j + 2]);
      if (drag) p1 += drag_force[j] * v[j] + drag_force[j + 1] * v[j + 1] + drag_force[j + 2] * v[j + 2];
    }
    p[0] = p0;
    p[1] = p1;
  }
  for (const EnergyWall &w : energy_walls) {
    if (!w.moving) continue;
    FixContactPropertyAtomWall *fc = w.mesh ? w.mesh->meshforceContactStress() : w.primitive;
    if (!fc) continue;
    for (int i = 0; i < nlocal; i++) {
      const int np = fc->n_partner(i);
      for (int j = 0; j < np; j++) {
        const double *h = fc->contacthistory(i, j);
        p[2] += h[0] * h[6] + h[1] * h[7] + h[2] * h[8];
      }
    }
  }
  p[2] += belt_power();  // the shells' belts (belts.cpp); STL belts are moving walls above
}

const Shell *FixGipsyCoupling::shell_of(const FixMeshSurface *m) const {
  for (const Shell &sh : shells)
    if (sh.fix_mesh == m) return &sh;
  return nullptr;
}

void FixGipsyCoupling::energy_setup() {
  if (!energy_on) return;
  drag_force.clear();  // setup computes no drag
  energy_powers(p_prev);
}

void FixGipsyCoupling::energy_step() {
  if (!energy_on) return;
  double p[3];
  energy_powers(p);
  const double h = 0.5 * update->dt;
  for (int k = 0; k < 3; k++) {
    works[k] += h * (p_prev[k] + p[k]);
    p_prev[k] = p[k];
  }
}

// Elastic energy of this rank's contacts: out[0] pairs, out[1] walls [J].
void FixGipsyCoupling::contact_energy(double *out) {
  out[0] = out[1] = 0.0;
  double **x = atom->x;
  double *radius = atom->radius;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int nt = energy_ntypes + 1;
  Pair *pair = force->pair;
  NeighList *list = pair ? pair->list : nullptr;
  if (list && pair_law != 0) {
    for (int ii = 0; ii < list->inum; ii++) {
      const int i = list->ilist[ii];
      const int *jl = list->firstneigh[i];
      for (int jj = 0; jj < list->numneigh[i]; jj++) {
        const int j = jl[jj];
        double d[3];
        sub3(x[i], x[j], d);
        const double r = std::sqrt(dot3(d, d)), rsum = radius[i] + radius[j];
        if (r >= rsum) continue;
        const int k = type[i] * nt + type[j];
        const double reff = radius[i] * radius[j] / rsum;
        double u = stored_energy(pair_law, hertz_coef[k], penalty_coef[k], reff, rsum - r);
        if (!cohesion_coef.empty()) u += cohesion_pair(cohesion_coef[k], r, radius[i], radius[j]);
        out[0] += (j < nlocal ? 1.0 : 0.5) * u;
      }
    }
  }
  for (const EnergyWall &w : energy_walls) {
    FixContactPropertyAtomWall *fc = w.mesh ? w.mesh->meshforceContactStress() : w.primitive;
    if (!fc) continue;
    const Shell *sh = w.mesh ? shell_of(w.mesh) : nullptr;
    for (int i = 0; i < nlocal; i++) {
      const int np = fc->n_partner(i);
      for (int j = 0; j < np; j++) {
        if (sh) {
          const int t = fc->partner(i, j);
          if (t < 0 || t >= sh->ntri || behind(*sh, i, t)) continue;  // taken out by one_sided
        }
        const double *h = fc->contacthistory(i, j);
        const double dist = std::sqrt(h[3] * h[3] + h[4] * h[4] + h[5] * h[5]);
        const double delta = radius[i] - dist;
        const int k = type[i] * nt + w.type;
        out[1] += stored_energy(w.law, hertz_coef[k], penalty_coef[k], radius[i], delta);
        if (!cohesion_coef.empty() && delta > 0.0) out[1] += cohesion_wall(cohesion_coef[k], dist, radius[i]);
      }
    }
  }
}

}  // namespace gipsy

using namespace gipsy;

extern "C" {

// Switch the books on: the particles' group, gravity (the vector fix gravity applies), the
// pair style's law (0 none, 1 Hertz, 2 penalty) and the coefficient tables by type pair,
// (ntypes + 1)^2 row-major with row/column 0 unused: 8/15 Y* (Hertz) and 1/2 k_n (penalty).
void gh_energy_setup(void *fixp, const char *group, const double *g, int pair_law, int ntypes,
                     const double *hertz, const double *penalty) {
  FixGipsyCoupling *fix = as_fix(fixp);
  const int ig = fix->group->find(group);
  fix->energy_groupbit = ig >= 0 ? fix->group->bitmask[ig] : 0;
  for (int k = 0; k < 3; k++) fix->gravity[k] = g[k];
  fix->pair_law = pair_law;
  fix->energy_ntypes = ntypes;
  const size_t n = size_t(ntypes + 1) * (ntypes + 1);
  fix->hertz_coef.assign(hertz, hertz + n);
  fix->penalty_coef.assign(penalty, penalty + n);
  fix->energy_on = true;
}

// Add a wall: a primitive wall/gran fix (mesh = 0; its contacts are the fix
// contactforces_stress_<id> that store_force_contact_stress yes makes) or a fix mesh/surface
// (mesh = 1), with its law, its atom type and whether it moves (its contacts' work is then booked;
// shells are not: their work is the shell's interface work). Returns 0, or -1 if not found.
int gh_energy_wall(void *fixp, const char *id, int mesh, int law, int type, int moving) {
  FixGipsyCoupling *fix = as_fix(fixp);
  FixGipsyCoupling::EnergyWall w;
  if (mesh) {
    w.mesh = dynamic_cast<FixMeshSurface *>(fix->modify->find_fix_id(id));
    if (!w.mesh) return -1;
  } else {
    const std::string name = std::string("contactforces_stress_") + id;
    w.primitive = dynamic_cast<FixContactPropertyAtomWall *>(fix->modify->find_fix_id(name.c_str()));
    if (!w.primitive) return -1;
  }
  w.law = law;
  w.type = type;
  w.moving = moving != 0;
  fix->energy_walls.push_back(w);
  return 0;
}

// Collective. out: [pair contact energy, wall contact energy, work of the contact forces on the
// particles, work of the drag, work of the moving walls], sums over all ranks.
void gh_energy(void *fixp, double *out) {
  FixGipsyCoupling *fix = as_fix(fixp);
  double loc[5] = {0, 0, 0, 0, 0};
  if (fix->energy_on) {
    fix->contact_energy(loc);
    for (int k = 0; k < 3; k++) loc[2 + k] = fix->works[k];
  }
  MPI_Allreduce(loc, out, 5, MPI_DOUBLE, MPI_SUM, fix->world);
}

// The running sums (works, then the powers at the last step), 6 values: read them (set = 0;
// collective, sums over ranks) or put them back (set = 1; rank 0 holds them, the others zero).
void gh_energy_books(void *fixp, int set, double *values) {
  FixGipsyCoupling *fix = as_fix(fixp);
  if (set) {
    const bool root = fix->comm->me == 0;
    for (int k = 0; k < 3; k++) {
      fix->works[k] = root ? values[k] : 0.0;
      fix->p_prev[k] = root ? values[3 + k] : 0.0;
    }
    return;
  }
  double loc[6];
  for (int k = 0; k < 3; k++) {
    loc[k] = fix->works[k];
    loc[3 + k] = fix->p_prev[k];
  }
  MPI_Allreduce(loc, values, 6, MPI_DOUBLE, MPI_SUM, fix->world);
}

}  // extern "C"
