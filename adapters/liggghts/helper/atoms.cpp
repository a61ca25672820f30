// SPDX-License-Identifier: GPL-3.0-or-later
//
// Atoms by tag: gather (collective, every rank gets every value), scatter, counts.
#include "gipsy_helper.h"

using namespace gipsy;

extern "C" {

// Collective. For each tag, every rank receives the owner's values (zeros and found=0 if lost).
void gh_gather_atoms(void *handle, int n, const int *tags, double *x, double *v, double *omega, double *radius,
                     double *rmass, int *type, int *found, double *f, double *torque) {
  LAMMPS *lmp = as_lmp(handle);
  Atom *atom = lmp->atom;
  const int nlocal = atom->nlocal;
  double *vec3[5] = {x, v, omega, f, torque};
  double **src[5] = {atom->x, atom->v, atom->omega, atom->f, atom->torque};
  for (double *a : vec3)
    if (a) std::fill(a, a + 3 * n, 0.0);
  std::fill(radius, radius + n, 0.0); std::fill(rmass, rmass + n, 0.0);
  std::fill(type, type + n, 0); std::fill(found, found + n, 0);
  for (int s = 0; s < n; s++) {
    // a tag above the map's range (not created yet, or the largest ones removed) is not there
    if (tags[s] < 1 || tags[s] > atom->map_tag_max) continue;
    const int i = atom->map(tags[s]);
    if (i < 0 || i >= nlocal) continue;
    for (int q = 0; q < 5; q++)
      if (vec3[q])
        for (int k = 0; k < 3; k++) vec3[q][3 * s + k] = src[q][i][k];
    radius[s] = atom->radius[i];
    rmass[s] = atom->rmass[i];
    type[s] = atom->type[i];
    found[s] = 1;
  }
  MPI_Comm w = lmp->world;
  for (double *a : vec3)
    if (a) MPI_Allreduce(MPI_IN_PLACE, a, 3 * n, MPI_DOUBLE, MPI_SUM, w);
  MPI_Allreduce(MPI_IN_PLACE, radius, n, MPI_DOUBLE, MPI_SUM, w);
  MPI_Allreduce(MPI_IN_PLACE, rmass, n, MPI_DOUBLE, MPI_SUM, w);
  MPI_Allreduce(MPI_IN_PLACE, type, n, MPI_INT, MPI_SUM, w);
  MPI_Allreduce(MPI_IN_PLACE, found, n, MPI_INT, MPI_SUM, w);
}

// Set the given per-atom values (any pointer may be NULL) on the owning rank. Not collective.
void gh_scatter_atoms(void *handle, int n, const int *tags, const double *x, const double *v, const double *omega,
                      const double *radius, const double *rmass, const double *f, const double *torque) {
  Atom *atom = as_lmp(handle)->atom;
  const int nlocal = atom->nlocal;
  const double *vec3[5] = {x, v, omega, f, torque};
  double **dst[5] = {atom->x, atom->v, atom->omega, atom->f, atom->torque};
  for (int s = 0; s < n; s++) {
    if (tags[s] < 1 || tags[s] > atom->map_tag_max) continue;  // not there (see gh_gather_atoms)
    const int i = atom->map(tags[s]);
    if (i < 0 || i >= nlocal) continue;
    for (int q = 0; q < 5; q++)
      if (vec3[q])
        for (int k = 0; k < 3; k++) dst[q][i][k] = vec3[q][3 * s + k];
    if (radius) atom->radius[i] = radius[s];
    if (rmass) atom->rmass[i] = rmass[s];
  }
}

// Collective: the number of atoms and the largest tag.
void gh_atom_counts(void *handle, long long *natoms, int *maxtag) {
  LAMMPS *lmp = as_lmp(handle);
  int m = 0;
  for (int i = 0; i < lmp->atom->nlocal; i++) m = std::max(m, lmp->atom->tag[i]);
  MPI_Allreduce(MPI_IN_PLACE, &m, 1, MPI_INT, MPI_MAX, lmp->world);
  *maxtag = m;
  *natoms = (long long)lmp->atom->natoms;
}

}  // extern "C"
