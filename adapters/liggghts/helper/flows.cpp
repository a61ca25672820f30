// SPDX-License-Identifier: GPL-3.0-or-later
//
// Particle inflow and outflow between runs (gipsy_liggghts/inlets.py): atoms created with the
// tags the caller gives (so ids stay unique over a run and a restart repeats it), atoms removed
// from a box, and the count and mass of a group. Every function is collective.
//
// Both change the local atom arrays outside a run, as LIGGGHTS' create_atoms and delete_atoms do:
// the ghosts are dropped (nghost = 0), the tag map is rebuilt, and the caller forces a re-neighbour
// at the next step (the neighbour lists refer to the old local indices).
#include "atom_vec.h"
#include "gipsy_helper.h"

using namespace gipsy;

namespace {

int group_bit(LAMMPS *lmp, const char *group) {
  const int g = lmp->group->find(group);
  return g < 0 ? 0 : lmp->group->bitmask[g];
}

void remap(LAMMPS *lmp) {
  Atom *atom = lmp->atom;
  bigint nlocal = atom->nlocal;
  MPI_Allreduce(&nlocal, &atom->natoms, 1, MPI_LMP_BIGINT, MPI_SUM, lmp->world);
  atom->nghost = 0;
  if (atom->map_style) {
    atom->map_init();
    atom->map_set();
  }
}

bool in_box(const double *x, const double *lo, const double *hi) {
  return x[0] >= lo[0] && x[0] <= hi[0] && x[1] >= lo[1] && x[1] <= hi[1] && x[2] >= lo[2] && x[2] <= hi[2];
}

}  // namespace

extern "C" {

// Create n spheres (tags, types, centres x, velocities v, radii, masses, forces f), each on the rank
// whose sub-domain holds its centre, in group `group` (and all), without spin. f is the force of
// the step before (velocity Verlet's first half-kick uses it): gravity and drag for a new sphere.
// Returns the number created over all ranks (n unless a centre lies outside the box).
int gh_create_atoms(void *handle, int n, const int *tags, const int *types, const double *x, const double *v,
                    const double *radius, const double *rmass, const double *f, const char *group) {
  LAMMPS *lmp = as_lmp(handle);
  Atom *atom = lmp->atom;
  Domain *domain = lmp->domain;
  const int bit = group_bit(lmp, group);
  int made = 0;
  for (int s = 0; s < n; s++) {
    const double *p = x + 3 * s;
    bool mine = true;
    for (int k = 0; k < 3; k++) {
      // the upper face of the last sub-domain belongs to it (as create_atoms single)
      const bool last = domain->subhi[k] >= domain->boxhi[k];
      mine = mine && p[k] >= domain->sublo[k] && (p[k] < domain->subhi[k] || (last && p[k] <= domain->subhi[k]));
    }
    if (!mine) continue;
    atom->avec->create_atom(types[s], const_cast<double *>(p));
    const int m = atom->nlocal - 1;
    atom->tag[m] = tags[s];
    atom->mask[m] = 1 | bit;
    for (int k = 0; k < 3; k++) {
      atom->v[m][k] = v[3 * s + k];
      atom->omega[m][k] = 0.0;
      atom->f[m][k] = f[3 * s + k];
      atom->torque[m][k] = 0.0;
    }
    atom->radius[m] = radius[s];
    atom->rmass[m] = rmass[s];
    if (atom->density)
      atom->density[m] = rmass[s] / (4.0 / 3.0 * M_PI * radius[s] * radius[s] * radius[s]);
    for (int j = 0; j < lmp->modify->nfix; j++) {
      Fix *fix = lmp->modify->fix[j];
      if (fix->create_attribute) {
        fix->pre_set_arrays();
        fix->set_arrays(m);
      }
    }
    made++;
  }
  MPI_Allreduce(MPI_IN_PLACE, &made, 1, MPI_INT, MPI_SUM, lmp->world);
  if (made > 0) remap(lmp);
  return made;
}

// Every outlet of a coupling step in one call: remove the atoms of `group` in each of the n boxes
// (boxes: lo, hi per box, 6 numbers each): those whose centre lies in the box. out: per box {count,
// mass, kinetic energy (translation and spin, I = 2/5 m r^2, as the energy audit counts them),
// sum of m x (3)}, then the count and mass of `group` left (all ranks). One reduction for all.
void gh_remove_in_boxes(void *handle, const char *group, int n, const double *boxes, double *out) {
  LAMMPS *lmp = as_lmp(handle);
  Atom *atom = lmp->atom;
  const int bit = group_bit(lmp, group);
  std::vector<double> sums(6 * size_t(n) + 2, 0.0);
  int i = 0;
  while (i < atom->nlocal) {
    int hit = -1;
    if (atom->mask[i] & bit)
      for (int b = 0; b < n && hit < 0; b++)
        if (in_box(atom->x[i], boxes + 6 * b, boxes + 6 * b + 3)) hit = b;
    if (hit < 0) {
      if (atom->mask[i] & bit) {
        sums[6 * n] += 1.0;
        sums[6 * n + 1] += atom->rmass[i];
      }
      i++;
      continue;
    }
    double *s = sums.data() + 6 * hit;
    const double m = atom->rmass[i];
    const double *v = atom->v[i];
    const double *w = atom->omega[i];
    const double r = atom->radius[i];
    s[0] += 1.0;
    s[1] += m;
    s[2] += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) + 0.2 * m * r * r * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    for (int k = 0; k < 3; k++) s[3 + k] += m * atom->x[i][k];
    atom->avec->copy(atom->nlocal - 1, i, 1);
    atom->nlocal--;
  }
  MPI_Allreduce(sums.data(), out, 6 * n + 2, MPI_DOUBLE, MPI_SUM, lmp->world);
  double removed = 0.0;
  for (int b = 0; b < n; b++) removed += out[6 * b];
  if (removed > 0.0) remap(lmp);
}

// Remove the atoms whose tags are given (those present); returns how many were removed.
int gh_remove_tags(void *handle, int n, const int *tags) {
  LAMMPS *lmp = as_lmp(handle);
  Atom *atom = lmp->atom;
  std::set<int> gone(tags, tags + n);
  int removed = 0;
  int i = 0;
  while (i < atom->nlocal) {
    if (gone.count(atom->tag[i])) {
      atom->avec->copy(atom->nlocal - 1, i, 1);
      atom->nlocal--;
      removed++;
    } else {
      i++;
    }
  }
  MPI_Allreduce(MPI_IN_PLACE, &removed, 1, MPI_INT, MPI_SUM, lmp->world);
  if (removed > 0) remap(lmp);
  return removed;
}

// out = {count, mass} of the atoms of `group` (all ranks).
void gh_group_sums(void *handle, const char *group, double *out) {
  LAMMPS *lmp = as_lmp(handle);
  Atom *atom = lmp->atom;
  const int bit = group_bit(lmp, group);
  double sums[2] = {0.0, 0.0};
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & bit) {
      sums[0] += 1.0;
      sums[1] += atom->rmass[i];
    }
  MPI_Allreduce(sums, out, 2, MPI_DOUBLE, MPI_SUM, lmp->world);
}

// The centres and radii (x, y, z, r) of the atoms of `group` with centre in [lo, hi], up to maxn,
// on every rank, in tag order; returns how many there are (may exceed maxn: call again larger).
int gh_atoms_in_box(void *handle, const char *group, const double *lo, const double *hi, int maxn, double *xr) {
  LAMMPS *lmp = as_lmp(handle);
  Atom *atom = lmp->atom;
  const int bit = group_bit(lmp, group);
  std::vector<double> mine;
  for (int i = 0; i < atom->nlocal; i++)
    if ((atom->mask[i] & bit) && in_box(atom->x[i], lo, hi)) {
      mine.push_back(double(atom->tag[i]));
      for (int k = 0; k < 3; k++) mine.push_back(atom->x[i][k]);
      mine.push_back(atom->radius[i]);
    }
  int nprocs = lmp->comm->nprocs;
  int len = int(mine.size());
  std::vector<int> lens(nprocs), offs(nprocs, 0);
  MPI_Allgather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, lmp->world);
  int total = 0;
  for (int p = 0; p < nprocs; p++) {
    offs[p] = total;
    total += lens[p];
  }
  std::vector<double> all(std::max(total, 1));
  MPI_Allgatherv(mine.data(), len, MPI_DOUBLE, all.data(), lens.data(), offs.data(), MPI_DOUBLE, lmp->world);
  const int count = total / 5;
  std::vector<std::pair<int, int>> order;
  for (int s = 0; s < count; s++) order.push_back({int(all[5 * s]), s});
  std::sort(order.begin(), order.end());
  for (int q = 0; q < std::min(count, maxn); q++)
    for (int k = 0; k < 4; k++) xr[4 * q + k] = all[5 * order[q].second + 1 + k];
  return count;
}

}  // extern "C"
