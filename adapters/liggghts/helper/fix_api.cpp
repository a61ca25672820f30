// SPDX-License-Identifier: GPL-3.0-or-later
//
// The C interface of the coupling fix: create it, register beams and shells, set the target
// states of an advance, reset them at a restore, read the loads, the work and the timers.
#include "gipsy_helper.h"
#include "universe.h"

using namespace gipsy;

extern "C" {

int gh_version() { return 1; }

// The version string LIGGGHTS was built with (the text of its banner), e.g.
// "Version LIGGGHTS-PUBLIC 3.8.0, compiled 2025-03-01-12:12:48, git commit unknown".
const char *gh_liggghts_version(void *handle) { return as_lmp(handle)->universe->version; }

// Create the coupling fix and append it to LIGGGHTS' fix list (before the first run).
void *gh_fix_create(void *handle) {
  LAMMPS *lmp = as_lmp(handle);
  Modify *m = lmp->modify;
  char a0[] = "gipsy_coupling", a1[] = "all", a2[] = "gipsy/coupling";
  char *args[3] = {a0, a1, a2};
  FixGipsyCoupling *fix = new FixGipsyCoupling(lmp, 3, args);
  if (m->nfix == m->maxfix) {
    m->maxfix += 4;
    m->fix = (Fix **)lmp->memory->srealloc(m->fix, m->maxfix * sizeof(Fix *), "modify:fix");
    lmp->memory->grow(m->fmask, m->maxfix, "modify:fmask");
  }
  m->fix[m->nfix] = fix;
  m->fmask[m->nfix] = fix->setmask();
  m->nfix++;
  fix->post_create();
  return fix;
}

void gh_fix_drag(void *fixp, int law, double coeff, const char *group) {
  FixGipsyCoupling *fix = as_fix(fixp);
  const int ig = fix->group->find(group);
  fix->particle_groupbit = ig >= 0 ? fix->group->bitmask[ig] : 0;
  fix->drag_law = law;
  fix->drag_coeff = coeff;
}

// Register a beam (spheres with tags first_tag..first_tag+count-1) at positions x (count*3).
int gh_beam_add(void *fixp, int first_tag, int count, const double *x) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Beam b;
  b.first_tag = first_tag;
  b.count = count;
  b.x_old.assign(x, x + 3 * count);
  b.x_new = b.x_old;
  b.v.assign(3 * count, 0.0);
  b.omega.assign(3 * count, 0.0);
  b.force.assign(3 * count, 0.0);
  b.torque.assign(3 * count, 0.0);
  b.f_prev.assign(3 * count, 0.0);
  b.force_end.assign(3 * count, 0.0);
  b.torque_end.assign(3 * count, 0.0);
  b.t_prev.assign(3 * count, 0.0);
  fix->beams.push_back(b);
  return int(fix->beams.size()) - 1;
}

// After the first run (LIGGGHTS distributes mesh elements at setup): register a shell whose
// LIGGGHTS mesh is the fix mesh/surface `mesh_fix_id` (prepared by gh_mesh_prepare). Collective. Returns the largest distance between the
// LIGGGHTS mesh nodes and x[tri] (a check that LIGGGHTS kept the element and node order), or
// -1 if the fix is not a surface mesh, -2 if the element count differs.
double gh_shell_add(void *fixp, const char *mesh_fix_id, int nnodes, int ntri, const int *tri, const double *x,
                    int *index) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Fix *f = fix->modify->find_fix_id(mesh_fix_id);
  FixMeshSurface *fm = dynamic_cast<FixMeshSurface *>(f);
  if (!fm) return -1.0;
  Shell sh;
  sh.fix_mesh = fm;
  sh.mesh = fm->triMesh();
  if (sh.mesh->sizeGlobal() != ntri) return -1000.0 - sh.mesh->sizeGlobal();
  sh.nnodes = nnodes;
  sh.ntri = ntri;
  sh.tri.assign(tri, tri + 3 * ntri);
  sh.x_old.assign(x, x + 3 * nnodes);
  sh.x_new = sh.x_old;
  sh.x = sh.x_old;
  sh.v.assign(3 * nnodes, 0.0);
  sh.force.assign(3 * nnodes, 0.0);
  sh.f_prev.assign(3 * nnodes, 0.0);
  sh.force_end.assign(3 * nnodes, 0.0);
  sh.normal.assign(3 * ntri, 0.0);
  sh.edge_active.assign(3 * ntri, 1);
  sh.corner_active.assign(3 * ntri, 0);
  sh.neigh_tri.assign(3 * ntri, -1);
  sh.neigh_edge.assign(3 * ntri, -1);
  sh.node_elems.assign(nnodes, {});
  std::map<std::pair<int, int>, std::pair<int, int>> edges;
  for (int t = 0; t < ntri; t++) {
    for (int j = 0; j < 3; j++) {
      sh.node_elems[tri[3 * t + j]].push_back(std::make_pair(t, j));
      int a = tri[3 * t + j], b = tri[3 * t + (j + 1) % 3];
      auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = edges.find(key);
      if (it == edges.end()) {
        edges[key] = std::make_pair(t, j);
      } else {
        const int u = it->second.first, ju = it->second.second;
        sh.neigh_tri[3 * t + j] = u; sh.neigh_edge[3 * t + j] = ju;
        sh.neigh_tri[3 * u + ju] = t; sh.neigh_edge[3 * u + ju] = j;
      }
    }
  }
  sh.node_nbrs.assign(nnodes, {});
  for (const auto &e : edges) {
    sh.node_nbrs[e.first.first].push_back(e.first.second);
    sh.node_nbrs[e.first.second].push_back(e.first.first);
  }
  // check that LIGGGHTS' element e holds the nodes tri[id(e)] in this order
  TriMesh *m = sh.mesh;
  const int nall = m->sizeLocal() + m->sizeGhost();
  double dev = 0.0;
  for (int e = 0; e < nall; e++) {
    const int t = m->id(e);
    if (t < 0 || t >= ntri) return -3.0 - 1e6 * t;
    for (int j = 0; j < 3; j++) {
      double d[3];
      sub3(m->node_(e)[j], &x[3 * tri[3 * t + j]], d);
      dev = std::max(dev, std::sqrt(dot3(d, d)));
    }
  }
  MPI_Allreduce(MPI_IN_PLACE, &dev, 1, MPI_DOUBLE, MPI_MAX, fix->world);
  fix->shells.push_back(sh);
  *index = int(fix->shells.size()) - 1;
  return dev;
}

// Start an advance of nsteps DEM steps: zero the accumulators.
void gh_fix_begin(void *fixp, int nsteps, int interpolate) {
  FixGipsyCoupling *fix = as_fix(fixp);
  fix->nsteps = nsteps;
  fix->step = 0;
  fix->nacc = 0;
  fix->interpolate = interpolate != 0;
  for (Beam &b : fix->beams) {
    std::fill(b.force.begin(), b.force.end(), 0.0);
    std::fill(b.torque.begin(), b.torque.end(), 0.0);
    std::fill(b.force_end.begin(), b.force_end.end(), 0.0);
    std::fill(b.torque_end.begin(), b.torque_end.end(), 0.0);
    b.work = 0.0;
  }
  for (Shell &s : fix->shells) {
    std::fill(s.force.begin(), s.force.end(), 0.0);
    std::fill(s.force_end.begin(), s.force_end.end(), 0.0);
    s.work = 0.0;
  }
}

// Finish an advance: the written target becomes the start of the next interpolation.
void gh_fix_end(void *fixp) {
  FixGipsyCoupling *fix = as_fix(fixp);
  for (Beam &b : fix->beams) b.x_old = b.x_new;
  for (Shell &s : fix->shells) {
    s.x_old = s.x_new;
    s.moving = false;
  }
}

// Set a target state: positions x (NULL keeps), velocities v (NULL keeps), spins omega (beams).
void gh_beam_set(void *fixp, int ib, const double *x, const double *v, const double *omega) {
  Beam &b = as_fix(fixp)->beams[ib];
  if (x) b.x_new.assign(x, x + 3 * b.count);
  if (v) b.v.assign(v, v + 3 * b.count);
  if (omega) b.omega.assign(omega, omega + 3 * b.count);
}

void gh_shell_set(void *fixp, int is, const double *x, const double *v) {
  Shell &s = as_fix(fixp)->shells[is];
  if (x) {
    s.x_new.assign(x, x + 3 * s.nnodes);
    s.moving = true;
    s.applied = -1.0;
  }
  if (v) {
    s.v.assign(v, v + 3 * s.nnodes);
    s.moving = true;  // velocities are written into the mesh with the nodes
    s.applied = -1.0;
  }
}

// Jump to a state (restore): old = new = x, and apply it to LIGGGHTS now.
void gh_shell_reset(void *fixp, int is, const double *x, const double *v) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Shell &s = fix->shells[is];
  s.x_old.assign(x, x + 3 * s.nnodes);
  s.x_new = s.x_old;
  s.x = s.x_old;
  s.v.assign(v, v + 3 * s.nnodes);
  s.moving = false;
  s.side.clear();  // a jump: contacts are judged again by the side they are on (one_sided.cpp)
  fix->apply_shell(s);
  fix->next_reneighbor = fix->update->ntimestep + 1;
}

void gh_beam_reset(void *fixp, int ib, const double *x, const double *v, const double *omega) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Beam &b = fix->beams[ib];
  b.x_old.assign(x, x + 3 * b.count);
  b.x_new = b.x_old;
  b.v.assign(v, v + 3 * b.count);
  b.omega.assign(omega, omega + 3 * b.count);
  fix->next_reneighbor = fix->update->ntimestep + 1;
}

// The loads at the last step, which start the next advance's trapezoidal sum: get (collective:
// summed over ranks) or set (the full value on rank 0, zero elsewhere, so the sum is kept).
void gh_beam_prev(void *fixp, int ib, int set, double *f, double *t) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Beam &b = fix->beams[ib];
  if (set) {
    const bool root = fix->comm->me == 0;
    for (int k = 0; k < 3 * b.count; k++) {
      b.f_prev[k] = root ? f[k] : 0.0;
      b.t_prev[k] = root ? t[k] : 0.0;
    }
    return;
  }
  MPI_Allreduce(b.f_prev.data(), f, 3 * b.count, MPI_DOUBLE, MPI_SUM, fix->world);
  MPI_Allreduce(b.t_prev.data(), t, 3 * b.count, MPI_DOUBLE, MPI_SUM, fix->world);
}

void gh_shell_prev(void *fixp, int is, int set, double *f) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Shell &s = fix->shells[is];
  if (set) {
    const bool root = fix->comm->me == 0;
    for (int k = 0; k < 3 * s.nnodes; k++) s.f_prev[k] = root ? f[k] : 0.0;
    return;
  }
  MPI_Allreduce(s.f_prev.data(), f, 3 * s.nnodes, MPI_DOUBLE, MPI_SUM, fix->world);
}

void gh_fix_force_reneighbor(void *fixp) {
  FixGipsyCoupling *fix = as_fix(fixp);
  fix->next_reneighbor = fix->update->ntimestep + 1;
}

// Collective. The sums over the advance of the loads on the structure (trapezoidal: impulse / dt
// per step; or, with end_of_step, the plain sum of the end-of-step loads) and the work [J]; the
// caller divides by the step count.
int gh_beam_loads(void *fixp, int ib, int end_of_step, double *force, double *torque, double *work) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Beam &b = fix->beams[ib];
  const std::vector<double> &f = end_of_step ? b.force_end : b.force, &t = end_of_step ? b.torque_end : b.torque;
  MPI_Allreduce(f.data(), force, 3 * b.count, MPI_DOUBLE, MPI_SUM, fix->world);
  MPI_Allreduce(t.data(), torque, 3 * b.count, MPI_DOUBLE, MPI_SUM, fix->world);
  MPI_Allreduce(&b.work, work, 1, MPI_DOUBLE, MPI_SUM, fix->world);
  return fix->nacc;
}

int gh_shell_loads(void *fixp, int is, int end_of_step, double *force, double *work) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Shell &s = fix->shells[is];
  const std::vector<double> &f = end_of_step ? s.force_end : s.force;
  MPI_Allreduce(f.data(), force, 3 * s.nnodes, MPI_DOUBLE, MPI_SUM, fix->world);
  MPI_Allreduce(&s.work, work, 1, MPI_DOUBLE, MPI_SUM, fix->world);
  return fix->nacc;
}

// Use LIGGGHTS' own geometry routines (1) or the helper's one-pass version (0, the default).
void gh_fix_exact_geometry(void *fixp, int exact) { as_fix(fixp)->exact_geometry = exact != 0; }

// Seconds spent in the coupling fix since creation: [set nodes + geometry, activity, rebuild
// check, load accumulation] (this rank).
void gh_fix_timers(void *fixp, double *out) {
  FixGipsyCoupling *fix = as_fix(fixp);
  for (int k = 0; k < 4; k++) out[k] = fix->timers[k];
}

}  // extern "C"
