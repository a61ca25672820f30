// SPDX-License-Identifier: GPL-3.0-or-later
//
// gipsy_helper: what LIGGGHTS' C library interface lacks, built against its installed headers.
//
//   * atoms by tag: gather (collective, every rank gets every value) and scatter;
//   * a coupling fix, inserted into LIGGGHTS' fix list, that at every DEM step
//       - moves beam spheres (atoms that are not integrated) and shell mesh nodes to positions
//         interpolated between the last two written states, sets their velocities, refreshes the
//         mesh geometry and edge/corner activity, and forces a re-neighbour when needed;
//       - applies the drag force to the particles;
//       - accumulates the contact force/moment on each beam sphere, the consistent nodal forces on
//         each shell (linear shape functions at each contact's closest point), and their work.
//
// LIGGGHTS keeps mesh nodes, surface properties and per-contact data in protected members with no
// accessor, so this file opens them up with the preprocessor (the layout of the classes does not
// change). Every exported function that communicates is collective on the engine's communicator.
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <list>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#define protected public
#define private public
#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "fix_contact_history.h"
#include "fix_contact_history_mesh.h"
#include "fix_property_atom.h"
#include "fix_contact_property_atom_wall.h"
#include "fix_mesh_surface.h"
#include "force.h"
#include "group.h"
#include "lammps.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "tri_mesh.h"
#include "update.h"
#undef protected
#undef private

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

struct Beam {
  int first_tag = 0;
  int count = 0;
  std::vector<double> x_old, x_new, v, omega;  // count*3
  std::vector<double> force, torque;           // accumulated over the advance, count*3
  std::vector<double> f_prev, t_prev, f_cur, t_cur;  // loads at the previous / this step
  std::vector<double> force_end, torque_end;         // sums of the end-of-step loads
  double work = 0.0;
};

struct Shell {
  FixMeshSurface *fix_mesh = nullptr;
  TriMesh *mesh = nullptr;
  int nnodes = 0, ntri = 0;
  std::vector<int> tri;                  // ntri*3 global node indices
  std::vector<int> neigh_tri, neigh_edge;  // ntri*3: neighbour across edge (j, j+1), or -1
  std::vector<std::vector<std::pair<int, int>>> node_elems;  // node -> (tri, local node)
  std::vector<std::vector<int>> node_nbrs;  // node -> the other ends of its edges (unique)
  std::vector<double> x_old, x_new, v, x;  // nnodes*3
  std::vector<double> normal;            // ntri*3
  std::vector<char> edge_active, corner_active;  // ntri*3, global
  std::vector<double> force;             // accumulated nodal forces, nnodes*3
  std::vector<double> f_prev, f_cur;     // nodal forces at the previous / this step
  std::vector<double> force_end;         // sum of the end-of-step nodal forces
  double work = 0.0;
  bool moving = false;       // a new target was set for this advance
  double applied = -1.0;     // interpolation parameter of the shape now in LIGGGHTS
};

inline void sub3(const double *a, const double *b, double *c) {
  c[0] = a[0] - b[0]; c[1] = a[1] - b[1]; c[2] = a[2] - b[2];
}
inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline void cross3(const double *a, const double *b, double *c) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

// Barycentric weights of the point of triangle (a, b, c) closest to p.
void closest_weights(const double *p, const double *a, const double *b, const double *c, double *w) {
  double ab[3], ac[3], ap[3];
  sub3(b, a, ab); sub3(c, a, ac); sub3(p, a, ap);
  const double d00 = dot3(ab, ab), d01 = dot3(ab, ac), d11 = dot3(ac, ac);
  const double d20 = dot3(ap, ab), d21 = dot3(ap, ac);
  const double den = d00 * d11 - d01 * d01;
  double v = (d11 * d20 - d01 * d21) / den;
  double u = (d00 * d21 - d01 * d20) / den;
  double s = 1.0 - v - u;
  if (s < 0.0 || v < 0.0 || u < 0.0) {
    // outside: take the closest point on the nearest edge
    const double *P[3] = {a, b, c};
    double best = 1e300, bw[3] = {1, 0, 0};
    for (int e = 0; e < 3; e++) {
      const double *q0 = P[e], *q1 = P[(e + 1) % 3];
      double d[3], r[3];
      sub3(q1, q0, d); sub3(p, q0, r);
      double t = dot3(r, d) / dot3(d, d);
      t = std::min(1.0, std::max(0.0, t));
      double q[3] = {q0[0] + t * d[0] - p[0], q0[1] + t * d[1] - p[1], q0[2] + t * d[2] - p[2]};
      double dist = dot3(q, q);
      if (dist < best) {
        best = dist;
        bw[0] = bw[1] = bw[2] = 0.0;
        bw[e] = 1.0 - t;
        bw[(e + 1) % 3] = t;
      }
    }
    w[0] = bw[0]; w[1] = bw[1]; w[2] = bw[2];
    return;
  }
  w[0] = s; w[1] = v; w[2] = u;
}

class FixGipsyCoupling : public Fix {
 public:
  std::vector<Beam> beams;
  std::vector<Shell> shells;
  int nsteps = 1, step = 0, nacc = 0;
  bool interpolate = true;
  int drag_law = 0;  // 0 none, 1 linear, 2 quadratic
  double drag_coeff = 0.0;
  int particle_groupbit = 0;
  double timers[4] = {0, 0, 0, 0};
  bool exact_geometry = false;  // true: LIGGGHTS' own (slower) geometry routines  // seconds: set nodes + geometry, activity, rebuild check, loads

  // error->one, with the message also on stderr first: it aborts without flushing any file
  void fatal(const char *file, int line, const char *msg) {
    std::fprintf(stderr, "gipsy-cosim: engine error on rank %d: %s\n", comm->me, msg);
    std::fflush(stderr);
    error->one(file, line, msg);
  }

  static double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }

  FixGipsyCoupling(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg) {
    force_reneighbor = 1;
    next_reneighbor = -1;
    nevery = 1;
  }

  int setmask() override { return INITIAL_INTEGRATE | PRE_NEIGHBOR | PRE_FORCE | POST_FORCE | END_OF_STEP; }

  // Wall contact histories: every mesh's FixContactHistoryMesh and every primitive wall's
  // per-atom history (fix property/atom "history_<wall id>"), in fix-list order.
  std::vector<FixContactHistoryMesh *> mesh_histories() {
    std::vector<FixContactHistoryMesh *> out;
    for (int k = 0; k < modify->nfix; k++)
      if (FixContactHistoryMesh *h = dynamic_cast<FixContactHistoryMesh *>(modify->fix[k])) out.push_back(h);
    return out;
  }
  std::vector<FixPropertyAtom *> primitive_histories() {
    std::vector<FixPropertyAtom *> out;
    for (int k = 0; k < modify->nfix; k++)
      if (std::strncmp(modify->fix[k]->id, "history_gp", 10) == 0)
        if (FixPropertyAtom *h = dynamic_cast<FixPropertyAtom *>(modify->fix[k])) out.push_back(h);
    return out;
  }
  // saved wall history, same on all ranks: ints = entries (kind, fix index, tag, n, dnum, n ids),
  // values = n * dnum per entry
  std::vector<int> wall_pending_i;
  std::vector<double> wall_pending_d;
  bool wall_pending = false;

  // At the first step after a restore, after FixContactHistoryMesh::pre_force has sized the
  // partner lists for the new mesh neighbour lists, put the saved mesh contacts in place.
  void pre_force(int) override {
    if (!wall_pending) return;
    wall_pending = false;
    std::vector<FixContactHistoryMesh *> mh = mesh_histories();
    // Empty every slot, not just the count: LIGGGHTS keeps the first npartner_ slots filled and
    // the rest at -1, and a contact made after the save would otherwise survive uncounted (its
    // later clean-up then punches a hole in the filled slots: "internal error").
    for (FixContactHistoryMesh *h : mh)
      for (int i = 0; i < atom->nlocal; i++) {
        const int cap = h->fix_nneighs_->get_vector_atom_int(i);
        std::fill_n(h->partner_[i], cap, -1);
        std::fill_n(h->contacthistory_[i], size_t(cap) * h->dnum_, 0.0);
        h->npartner_[i] = 0;
      }
    std::map<std::pair<int, int>, std::pair<size_t, size_t>> where;  // (fix, tag) -> offsets
    size_t oi = 0, od = 0;
    while (oi < wall_pending_i.size()) {
      const int kind = wall_pending_i[oi], idx = wall_pending_i[oi + 1], tag = wall_pending_i[oi + 2];
      const int n = wall_pending_i[oi + 3], dnum = wall_pending_i[oi + 4];
      if (kind == 0) where[std::make_pair(idx, tag)] = std::make_pair(oi, od);
      oi += 5 + n;
      od += size_t(n) * dnum;
    }
    for (int m = 0; m < int(mh.size()); m++) {
      FixContactHistoryMesh *h = mh[m];
      for (int i = 0; i < atom->nlocal; i++) {
        auto it = where.find(std::make_pair(m, atom->tag[i]));
        if (it == where.end()) continue;
        const size_t a = it->second.first, b = it->second.second;
        const int n = wall_pending_i[a + 3], dnum = wall_pending_i[a + 4];
        if (dnum != h->dnum_) continue;
        const int cap = h->fix_nneighs_->get_vector_atom_int(i);
        const int nn = std::min(n, cap);
        for (int k = 0; k < nn; k++) {
          h->partner_[i][k] = wall_pending_i[a + 5 + k];
          for (int d = 0; d < dnum; d++) h->contacthistory_[i][k * dnum + d] = wall_pending_d[b + k * dnum + d];
        }
        h->npartner_[i] = nn;
      }
    }
  }

  // Pair contact history (tangential springs) saved by gh_history_save, identical on all ranks:
  // ints = [dnum, (tag, n, n partner tags)...], values = n * dnum per atom, in the same order.
  std::vector<int> hist_i, pending_i;
  std::vector<double> hist_d, pending_d;
  bool history_pending = false;

  FixContactHistory *pair_history() {
    return dynamic_cast<FixContactHistory *>(modify->find_fix_style_strict("contacthistory", 0));
  }

  // At the re-neighbour step after a restore: after LIGGGHTS moved the partner lists with the
  // atoms (pre_exchange, exchange) and before the neighbour lists are built from them, put the
  // saved lists in place for the atoms this rank owns now.
  void pre_neighbor() override {
    if (!history_pending) return;
    history_pending = false;
    FixContactHistory *fh = pair_history();
    if (!fh || pending_i.empty() || pending_i[0] != fh->dnum_) return;
    const int dnum = fh->dnum_;
    std::map<int, std::pair<size_t, size_t>> where;  // tag -> (offset in ints of n, offset in values)
    size_t oi = 1, od = 0;
    while (oi < pending_i.size()) {
      const int tag = pending_i[oi], n = pending_i[oi + 1];
      where[tag] = std::make_pair(oi + 1, od);
      oi += 2 + n;
      od += size_t(n) * dnum;
    }
    std::fill_n(fh->npartner_, atom->nmax, 0);
    fh->ipage_->reset();
    fh->dpage_->reset();
    int maxtouch = 0;
    for (int i = 0; i < atom->nlocal; i++) {
      auto it = where.find(atom->tag[i]);
      const int n = it == where.end() ? 0 : pending_i[it->second.first];
      fh->partner_[i] = fh->ipage_->get(n);
      fh->contacthistory_[i] = fh->dpage_->get(dnum * n);
      if (n && (!fh->partner_[i] || !fh->contacthistory_[i])) fatal(FLERR, "gipsy: contact history overflow");
      for (int k = 0; k < n; k++) fh->partner_[i][k] = pending_i[it->second.first + 1 + k];
      for (int k = 0; k < n * dnum; k++) fh->contacthistory_[i][k] = pending_d[it->second.second + k];
      fh->npartner_[i] = n;
      maxtouch = std::max(maxtouch, n);
    }
    fh->maxtouch_ = maxtouch;
    comm->maxexchange_fix = std::max(comm->maxexchange_fix, (dnum + 1) * maxtouch + 1);
  }

  double alpha() const {
    if (!interpolate) return 1.0;
    return std::min(1.0, double(step) / double(std::max(nsteps, 1)));
  }

  void initial_integrate(int) override {
    step++;
    const double a = alpha();
    double **x = atom->x, **v = atom->v, **omega = atom->omega;
    const int nlocal = atom->nlocal;
    for (Beam &b : beams) {
      for (int s = 0; s < b.count; s++) {
        const int i = atom->map(b.first_tag + s);
        if (i < 0 || i >= nlocal) continue;
        for (int k = 0; k < 3; k++) {
          x[i][k] = b.x_old[3 * s + k] + a * (b.x_new[3 * s + k] - b.x_old[3 * s + k]);
          v[i][k] = b.v[3 * s + k];
          omega[i][k] = b.omega[3 * s + k];
        }
      }
    }
    for (Shell &sh : shells) {
      if (!sh.moving || a == sh.applied) continue;  // the shape in LIGGGHTS is already this one
      for (size_t k = 0; k < sh.x.size(); k++) sh.x[k] = sh.x_old[k] + a * (sh.x_new[k] - sh.x_old[k]);
      apply_shell(sh);
      sh.applied = a;
      const double t0 = now();
      if (sh.mesh->decideRebuild()) next_reneighbor = update->ntimestep;
      timers[2] += now() - t0;
    }
  }

  void post_force(int) override {
    if (drag_law == 0 || drag_coeff == 0.0) return;
    double **v = atom->v, **f = atom->f;
    int *mask = atom->mask;
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(mask[i] & particle_groupbit)) continue;
      double c = drag_coeff;
      if (drag_law == 2) c *= std::sqrt(dot3(v[i], v[i]));
      for (int k = 0; k < 3; k++) f[i][k] -= c * v[i][k];
    }
  }

  // Loads are accumulated with the trapezoidal rule over the step forces, which is what velocity
  // Verlet applies: the momentum change over n steps is dt (F_0 / 2 + F_1 + ... + F_n / 2).
  // Each rank keeps the loads of its own atoms at the previous step (zero for atoms it does not
  // own), so atoms changing owner are counted once in the sum over ranks.
  void setup(int) override {
    for (Beam &b : beams) current_beam(b, b.f_prev, b.t_prev);
    for (Shell &sh : shells) current_shell(sh, sh.f_prev);
  }

  void end_of_step() override {
    const double t_start = now();
    nacc++;
    const double dt = update->dt;
    for (Beam &b : beams) {
      current_beam(b, b.f_cur, b.t_cur);
      for (int k = 0; k < 3 * b.count; k++) {
        const double f = 0.5 * (b.f_prev[k] + b.f_cur[k]), t = 0.5 * (b.t_prev[k] + b.t_cur[k]);
        b.force[k] += f;
        b.torque[k] += t;
        b.force_end[k] += b.f_cur[k];
        b.torque_end[k] += b.t_cur[k];
        b.work += (f * b.v[k] + t * b.omega[k]) * dt;
      }
      std::swap(b.f_prev, b.f_cur);
      std::swap(b.t_prev, b.t_cur);
    }
    for (Shell &sh : shells) {
      current_shell(sh, sh.f_cur);
      for (int k = 0; k < 3 * sh.nnodes; k++) {
        const double f = 0.5 * (sh.f_prev[k] + sh.f_cur[k]);
        sh.force[k] += f;
        sh.force_end[k] += sh.f_cur[k];
        sh.work += f * sh.v[k] * dt;
      }
      std::swap(sh.f_prev, sh.f_cur);
    }
    timers[3] += now() - t_start;
  }

  // force and moment on each sphere of a beam now (owned atoms; zero for the others)
  void current_beam(Beam &b, std::vector<double> &fo, std::vector<double> &to) {
    double **f = atom->f, **torque = atom->torque;
    const int nlocal = atom->nlocal;
    fo.assign(3 * b.count, 0.0);
    to.assign(3 * b.count, 0.0);
    for (int s = 0; s < b.count; s++) {
      const int i = atom->map(b.first_tag + s);
      if (i < 0 || i >= nlocal) continue;
      for (int k = 0; k < 3; k++) {
        fo[3 * s + k] = f[i][k];
        to[3 * s + k] = torque[i][k];
      }
    }
  }

  // consistent nodal forces on a shell now, from the contacts of this rank's particles
  void current_shell(Shell &sh, std::vector<double> &out) {
    out.assign(3 * sh.nnodes, 0.0);
    FixContactPropertyAtomWall *fc = sh.fix_mesh->meshforceContactStress();
    if (!fc) return;
    double **x = atom->x;
    for (int i = 0; i < atom->nlocal; i++) {
      const int np = fc->n_partner(i);
      for (int j = 0; j < np; j++) {
        const int t = fc->partner(i, j);
        if (t < 0 || t >= sh.ntri) continue;
        const double *h = fc->contacthistory(i, j);
        const double F[3] = {-h[0], -h[1], -h[2]};  // stored: force on the particle
        const double c[3] = {x[i][0] - h[3], x[i][1] - h[4], x[i][2] - h[5]};
        const int *n = &sh.tri[3 * t];
        double w[3];
        closest_weights(c, &sh.x[3 * n[0]], &sh.x[3 * n[1]], &sh.x[3 * n[2]], w);
        for (int q = 0; q < 3; q++)
          for (int k = 0; k < 3; k++) out[3 * n[q] + k] += w[q] * F[k];
      }
    }
  }

  // write the current node positions into the mesh, refresh geometry and activity
  void apply_shell(Shell &sh) {
    const double t0 = now();
    TriMesh *m = sh.mesh;
    const int nlocal = m->sizeLocal(), nall = nlocal + m->sizeGhost();
    double ***node = m->node_.begin();
    MultiVectorContainer<double, 3, 3> *vc = m->prop().getElementProperty<MultiVectorContainer<double, 3, 3>>("v");
    double ***vel = vc ? vc->begin() : nullptr;
    for (int e = 0; e < nall; e++) {
      const int t = m->id(e);
      for (int j = 0; j < 3; j++) {
        const int g = sh.tri[3 * t + j];
        for (int k = 0; k < 3; k++) {
          node[e][j][k] = sh.x[3 * g + k];
          if (vel) vel[e][j][k] = sh.v[3 * g + k];
        }
      }
    }
    if (exact_geometry) {
      m->updateCenterRbound(0, nall);
      m->recalcLocalSurfProperties();
      m->recalcGhostSurfProperties();
    } else {
      fast_geometry(m);
    }
    const double t1 = now();
    timers[0] += t1 - t0;
    refresh_activity(sh);
    for (int e = 0; e < nall; e++) {
      const int t = m->id(e);
      for (int j = 0; j < 3; j++) {
        m->edgeActive(e)[j] = sh.edge_active[3 * t + j];
        m->cornerActive(e)[j] = sh.corner_active[3 * t + j];
      }
    }
    timers[1] += now() - t1;
  }

  // The element geometry of MultiNodeMesh::updateCenterRbound and SurfaceMesh::recalc*SurfProperties
  // in one pass over raw arrays (same formulas, about 4x faster). Non-degenerate triangles only
  // (the spec refuses degenerate ones). gh_shell_geometry_check compares the two.
  void fast_geometry(TriMesh *m) {
    const int nlocal = m->sizeLocal(), nall = nlocal + m->sizeGhost();
    double ***node = m->node_.begin();
    double **center = m->center_.begin();
    double *rbound = m->rBound_.begin();
    double ***ev = m->edgeVec_.begin(), ***en = m->edgeNorm_.begin();
    double **el = m->edgeLen_.begin(), **sn = m->surfaceNorm_.begin();
    double *area = m->area_.begin(), *acc = m->areaAcc_.begin();
    int *obtuse = m->obtuseAngleIndex_.begin();
    double own = 0.0, ghost = 0.0;
    for (int i = 0; i < nall; i++) {
      double **x = node[i];
      double *c = center[i];
      for (int k = 0; k < 3; k++) c[k] = (x[0][k] + x[1][k] + x[2][k]) / 3.0;
      double rb = 0.0;
      for (int j = 0; j < 3; j++) {
        double d[3];
        sub3(c, x[j], d);
        rb = std::max(rb, std::sqrt(dot3(d, d)));
        sub3(x[(j + 1) % 3], x[j], ev[i][j]);
        el[i][j] = std::sqrt(dot3(ev[i][j], ev[i][j]));
        for (int k = 0; k < 3; k++) ev[i][j][k] /= el[i][j];
      }
      rbound[i] = rb;
      double n[3];
      cross3(ev[i][0], ev[i][1], n);
      const double mag = std::sqrt(dot3(n, n));
      for (int k = 0; k < 3; k++) sn[i][k] = n[k] / mag;
      for (int j = 0; j < 3; j++) {
        cross3(ev[i][j], sn[i], en[i][j]);
        const double l = std::sqrt(dot3(en[i][j], en[i][j]));
        for (int k = 0; k < 3; k++) en[i][j][k] /= l;
      }
      // SurfaceMesh::calcObtuseAngleIndex is called for nodes 0, 1, 2 and each call overwrites
      // the index, so the last node decides; reproduced as is
      obtuse[i] = dot3(ev[i][2], ev[i][1]) > 0.0 ? 2 : -1;
      area[i] = 0.5 * mag * el[i][0] * el[i][1];
      acc[i] = area[i] + (i > 0 ? acc[i - 1] : 0.0);
      (i < nlocal ? own : ghost) += area[i];
    }
    m->areaMesh_(1) = own;
    m->areaMesh_(2) = ghost;
    MPI_Allreduce(&own, &m->areaMesh_(0), 1, MPI_DOUBLE, MPI_SUM, world);
    m->updateGlobalBoundingBox();
  }

  // LIGGGHTS' own rule (SurfaceMesh::handleSharedEdge / handleCorner), applied to the current shape
  void refresh_activity(Shell &sh) {
    const double curv = sh.mesh->curvature_;
    for (int t = 0; t < sh.ntri; t++) {
      const int *n = &sh.tri[3 * t];
      double e1[3], e2[3], nn[3];
      sub3(&sh.x[3 * n[1]], &sh.x[3 * n[0]], e1);
      sub3(&sh.x[3 * n[2]], &sh.x[3 * n[0]], e2);
      cross3(e1, e2, nn);
      const double l = std::sqrt(dot3(nn, nn));
      for (int k = 0; k < 3; k++) sh.normal[3 * t + k] = nn[k] / l;
    }
    std::fill(sh.edge_active.begin(), sh.edge_active.end(), 1);
    for (int t = 0; t < sh.ntri; t++) {
      for (int j = 0; j < 3; j++) {
        const int u = sh.neigh_tri[3 * t + j];
        if (u < 0 || u < t) continue;
        const int ju = sh.neigh_edge[3 * t + j];
        const bool coplanar = std::fabs(dot3(&sh.normal[3 * t], &sh.normal[3 * u])) >= curv;
        sh.edge_active[3 * t + j] = 0;       // lower id: inactive
        sh.edge_active[3 * u + ju] = coplanar ? 0 : 1;
      }
    }
    std::fill(sh.corner_active.begin(), sh.corner_active.end(), 0);
    double dirs[3 * 64];
    for (int g = 0; g < sh.nnodes; g++) {
      const auto &inc = sh.node_elems[g];
      if (inc.empty()) continue;
      bool any_active = false;
      int max_t = -1, max_j = -1;
      for (const auto &tj : inc) {
        const int t = tj.first, j = tj.second;
        if (t > max_t) { max_t = t; max_j = j; }
        // the two edges of t at its local node j: (j, j+1) and (j+2, j)
        if (sh.edge_active[3 * t + j] || sh.edge_active[3 * t + (j + 2) % 3]) any_active = true;
      }
      if (!any_active) continue;
      // colinear edges through the node (LIGGGHTS: then the edge contact covers the corner)
      const auto &nb = sh.node_nbrs[g];
      const int ne = std::min(int(nb.size()), 64);
      for (int a = 0; a < ne; a++) {
        double *d = &dirs[3 * a];
        sub3(&sh.x[3 * nb[a]], &sh.x[3 * g], d);
        const double l = std::sqrt(dot3(d, d));
        d[0] /= l; d[1] /= l; d[2] /= l;
      }
      bool colinear = false;
      for (int a = 0; a < ne && !colinear; a++)
        for (int b = a + 1; b < ne; b++)
          if (std::fabs(dot3(&dirs[3 * a], &dirs[3 * b])) > curv) { colinear = true; break; }
      if (!colinear) sh.corner_active[3 * max_t + max_j] = 1;
    }
  }
};

FixGipsyCoupling *as_fix(void *p) { return static_cast<FixGipsyCoupling *>(p); }
LAMMPS *as_lmp(void *p) { return static_cast<LAMMPS *>(p); }

std::string g_screen;
bool g_armed = false;

// At exit: if LIGGGHTS ended the process (Error::all closes its screen file, then calls exit),
// print its message, which is otherwise only in the screen file, to stderr.
void exit_report() {
  if (!g_armed) return;
  FILE *f = std::fopen(g_screen.c_str(), "r");
  if (!f) return;
  std::string text;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  std::fclose(f);
  const size_t i = text.rfind("ERROR");
  if (i == std::string::npos) return;
  std::fprintf(stderr, "gipsy-cosim: engine error: LIGGGHTS ended the process with a fatal error (screen file %s):\n%s\n",
               g_screen.c_str(), text.substr(i, 2000).c_str());
  std::fflush(stderr);
  // the exit code of gipsy_cosim.errors.EngineError (LIGGGHTS itself exits with 1, which is any
  // GipsyError's); _Exit from an exit handler ends at once (MPI is already finalized)
  std::_Exit(3);
}

}  // namespace

extern "C" {

int gh_version() { return 1; }

// Arm (or disarm) the exit report for a screen file.
void gh_exit_report(const char *screen, int armed) {
  static bool registered = false;
  g_screen = screen;
  g_armed = armed != 0;
  if (!registered) {
    std::atexit(exit_report);
    registered = true;
  }
}

// Make fatal messages survive MPI_Abort and reach the user. Error::one prints to the rank's screen
// and aborts without flushing, and ranks other than 0 have no screen at all. So every rank's screen
// becomes a line-buffered "tee": lines go to the file at once (rank 0: its screen file; other
// ranks: `rank_screen`, which only warnings and errors reach), and Error::one's "ERROR on proc"
// lines also to stderr. (Error::all's message is reported at exit by exit_report.)
struct ScreenTee {
  FILE *file;
  bool owns;  // close the file with the tee (the rank file), or leave it open (LIGGGHTS' own)
};

ssize_t tee_write(void *cookie, const char *buf, size_t n) {
  ScreenTee *t = static_cast<ScreenTee *>(cookie);
  std::fwrite(buf, 1, n, t->file);
  std::fflush(t->file);
  if (memmem(buf, n, "ERROR on proc", 13)) {
    std::fputs("gipsy-cosim: engine error: ", stderr);
    std::fwrite(buf, 1, n, stderr);
    std::fflush(stderr);
  }
  return ssize_t(n);
}

int tee_close(void *cookie) {
  ScreenTee *t = static_cast<ScreenTee *>(cookie);
  if (t->owns) std::fclose(t->file); else std::fflush(t->file);
  delete t;
  return 0;
}

std::map<void *, FILE *> g_screen_original;  // rank 0: each instance's own screen, put back on close

int gh_line_buffer_screens(void *handle, const char *rank_screen) {
  LAMMPS *lmp = as_lmp(handle);
  int me = 0;
  MPI_Comm_rank(lmp->world, &me);
  ScreenTee *t = nullptr;
  if (me == 0) {
    if (!lmp->screen) return 0;
    std::fflush(lmp->screen);
    g_screen_original[handle] = lmp->screen;
    t = new ScreenTee{lmp->screen, false};
  } else {
    if (lmp->screen) return 0;
    FILE *f = std::fopen(rank_screen, "w");
    if (!f) return 1;
    t = new ScreenTee{f, true};
  }
  cookie_io_functions_t io = {nullptr, tee_write, nullptr, tee_close};
  FILE *tee = fopencookie(t, "w", io);
  if (!tee) {
    if (t->owns) std::fclose(t->file);
    delete t;
    return 1;
  }
  std::setvbuf(tee, nullptr, _IOLBF, 0);
  lmp->screen = tee;
  return 0;
}

// Before lammps_close: close the tee and give LIGGGHTS its own screen back (rank 0) or none.
void gh_close_screens(void *handle) {
  LAMMPS *lmp = as_lmp(handle);
  int me = 0;
  MPI_Comm_rank(lmp->world, &me);
  auto it = g_screen_original.find(handle);
  if (me == 0 && it == g_screen_original.end()) return;
  if (lmp->screen) std::fclose(lmp->screen);
  lmp->screen = me == 0 ? it->second : nullptr;
  if (me == 0) g_screen_original.erase(it);
}

// ------------------------------------------------------------------------------------------ atoms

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

// ------------------------------------------------------------------------------------------ coupling fix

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

// Before the first run: make a fix mesh/surface deformable (enlarged cut-offs, rebuild decisions,
// nodal velocities "v" used by wall/gran for damping and friction). Returns 0, or -1 if the fix
// is not a surface mesh.
int gh_mesh_prepare(void *handle, const char *mesh_fix_id) {
  LAMMPS *lmp = as_lmp(handle);
  FixMeshSurface *fm = dynamic_cast<FixMeshSurface *>(lmp->modify->find_fix_id(mesh_fix_id));
  if (!fm) return -1;
  TriMesh *m = fm->triMesh();
  m->registerMove(false, true, false);
  if (!m->prop().getElementProperty<MultiVectorContainer<double, 3, 3>>("v"))
    m->prop().addElementProperty<MultiVectorContainer<double, 3, 3>>("v", "comm_exchange_borders", "frame_invariant",
                                                                      "restart_no");
  m->prop().getElementProperty<MultiVectorContainer<double, 3, 3>>("v")->setAll(0.0);
  return 0;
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

// Collective. Save the pair contact history of all atoms (synchronised from the neighbour lists
// first, as LIGGGHTS does before each re-neighbour); returns the sizes to copy out.
void gh_history_save(void *fixp, int *nint, int *ndouble) {
  FixGipsyCoupling *fix = as_fix(fixp);
  FixContactHistory *fh = fix->pair_history();
  std::vector<int> li;
  std::vector<double> ld;
  int dnum = 0;
  if (fh && fh->pair_gran_ && fh->pair_gran_->list) {
    fh->pre_exchange();
    dnum = fh->dnum_;
    for (int i = 0; i < fix->atom->nlocal; i++) {
      const int n = fh->npartner_[i];
      if (!n) continue;
      li.push_back(fix->atom->tag[i]);
      li.push_back(n);
      for (int k = 0; k < n; k++) li.push_back(fh->partner_[i][k]);
      for (int k = 0; k < n * dnum; k++) ld.push_back(fh->contacthistory_[i][k]);
    }
  }
  const int np = fix->comm->nprocs;
  int sizes[2] = {int(li.size()), int(ld.size())};
  std::vector<int> all(2 * np);
  MPI_Allgather(sizes, 2, MPI_INT, all.data(), 2, MPI_INT, fix->world);
  std::vector<int> ci(np), cd(np), di(np, 0), dd(np, 0);
  for (int r = 0; r < np; r++) {
    ci[r] = all[2 * r];
    cd[r] = all[2 * r + 1];
    if (r) {
      di[r] = di[r - 1] + ci[r - 1];
      dd[r] = dd[r - 1] + cd[r - 1];
    }
  }
  MPI_Allreduce(MPI_IN_PLACE, &dnum, 1, MPI_INT, MPI_MAX, fix->world);
  fix->hist_i.assign(1 + di[np - 1] + ci[np - 1], 0);
  fix->hist_d.assign(dd[np - 1] + cd[np - 1], 0.0);
  fix->hist_i[0] = dnum;
  MPI_Allgatherv(li.data(), sizes[0], MPI_INT, fix->hist_i.data() + 1, ci.data(), di.data(), MPI_INT, fix->world);
  MPI_Allgatherv(ld.data(), sizes[1], MPI_DOUBLE, fix->hist_d.data(), cd.data(), dd.data(), MPI_DOUBLE, fix->world);
  *nint = int(fix->hist_i.size());
  *ndouble = int(fix->hist_d.size());
}

void gh_history_copy(void *fixp, int *ints, double *values) {
  FixGipsyCoupling *fix = as_fix(fixp);
  std::copy(fix->hist_i.begin(), fix->hist_i.end(), ints);
  std::copy(fix->hist_d.begin(), fix->hist_d.end(), values);
}

// Restore a saved history at the next (forced) re-neighbour. Every rank passes the same data.
void gh_history_restore(void *fixp, int nint, const int *ints, int ndouble, const double *values) {
  FixGipsyCoupling *fix = as_fix(fixp);
  fix->pending_i.assign(ints, ints + nint);
  fix->pending_d.assign(values, values + ndouble);
  fix->history_pending = true;
  fix->next_reneighbor = fix->update->ntimestep + 1;
}

// Collective. Save the wall contact histories (meshes and primitive walls) of all atoms.
void gh_wall_history_save(void *fixp, int *nint, int *ndouble) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Atom *atom = fix->atom;
  std::vector<int> li;
  std::vector<double> ld;
  std::vector<FixContactHistoryMesh *> mh = fix->mesh_histories();
  for (int m = 0; m < int(mh.size()); m++) {
    FixContactHistoryMesh *h = mh[m];
    for (int i = 0; i < atom->nlocal; i++) {
      if (h->npartner_[i] <= 0) continue;
      // Between re-neighbourings the filled slots are not contiguous (a contact that ends leaves
      // a -1 hole; a new one takes any free slot): collect them from all slots, compacted.
      const int cap = h->fix_nneighs_->get_vector_atom_int(i);
      std::vector<int> slots;
      for (int k = 0; k < cap; k++)
        if (h->partner_[i][k] >= 0) slots.push_back(k);
      if (slots.empty()) continue;
      li.insert(li.end(), {0, m, atom->tag[i], int(slots.size()), h->dnum_});
      for (int k : slots) li.push_back(h->partner_[i][k]);
      for (int k : slots)
        for (int d = 0; d < h->dnum_; d++) ld.push_back(h->contacthistory_[i][k * h->dnum_ + d]);
    }
  }
  std::vector<FixPropertyAtom *> ph = fix->primitive_histories();
  for (int m = 0; m < int(ph.size()); m++) {
    FixPropertyAtom *h = ph[m];
    const int dnum = h->nvalues;
    for (int i = 0; i < atom->nlocal; i++) {
      const double *v = dnum == 1 ? &h->vector_atom[i] : h->array_atom[i];
      bool any = false;
      for (int d = 0; d < dnum; d++) any |= v[d] != 0.0;
      if (!any) continue;
      li.insert(li.end(), {1, m, atom->tag[i], 1, dnum, 0});
      for (int d = 0; d < dnum; d++) ld.push_back(v[d]);
    }
  }
  const int np = fix->comm->nprocs;
  int sizes[2] = {int(li.size()), int(ld.size())};
  std::vector<int> all(2 * np), ci(np), cd(np), di(np, 0), dd(np, 0);
  MPI_Allgather(sizes, 2, MPI_INT, all.data(), 2, MPI_INT, fix->world);
  for (int r = 0; r < np; r++) {
    ci[r] = all[2 * r];
    cd[r] = all[2 * r + 1];
    if (r) {
      di[r] = di[r - 1] + ci[r - 1];
      dd[r] = dd[r - 1] + cd[r - 1];
    }
  }
  fix->hist_i.assign(di[np - 1] + ci[np - 1], 0);
  fix->hist_d.assign(dd[np - 1] + cd[np - 1], 0.0);
  MPI_Allgatherv(li.data(), sizes[0], MPI_INT, fix->hist_i.data(), ci.data(), di.data(), MPI_INT, fix->world);
  MPI_Allgatherv(ld.data(), sizes[1], MPI_DOUBLE, fix->hist_d.data(), cd.data(), dd.data(), MPI_DOUBLE, fix->world);
  *nint = int(fix->hist_i.size());
  *ndouble = int(fix->hist_d.size());
}

// Restore saved wall histories: primitive walls now, meshes at the next step (after LIGGGHTS has
// rebuilt the mesh neighbour lists). Every rank passes the same data.
void gh_wall_history_restore(void *fixp, int nint, const int *ints, int ndouble, const double *values) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Atom *atom = fix->atom;
  std::vector<FixPropertyAtom *> ph = fix->primitive_histories();
  for (FixPropertyAtom *h : ph)
    for (int i = 0; i < atom->nlocal; i++)
      for (int d = 0; d < h->nvalues; d++) (h->nvalues == 1 ? h->vector_atom[i] : h->array_atom[i][d]) = 0.0;
  size_t oi = 0, od = 0;
  while (oi < size_t(nint)) {
    const int kind = ints[oi], idx = ints[oi + 1], tag = ints[oi + 2], n = ints[oi + 3], dnum = ints[oi + 4];
    if (kind == 1 && idx < int(ph.size()) && dnum == ph[idx]->nvalues) {
      const int i = atom->map(tag);
      if (i >= 0 && i < atom->nlocal)
        for (int d = 0; d < dnum; d++)
          (dnum == 1 ? ph[idx]->vector_atom[i] : ph[idx]->array_atom[i][d]) = values[od + d];
    }
    oi += 5 + n;
    od += size_t(n) * dnum;
  }
  fix->wall_pending_i.assign(ints, ints + nint);
  fix->wall_pending_d.assign(values, values + ndouble);
  fix->wall_pending = true;
  fix->next_reneighbor = fix->update->ntimestep + 1;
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

// Test of fast_geometry: recompute a shell's geometry both ways at its current shape; returns the
// largest difference over centres, bounding radii, edge vectors/lengths/normals, surface normals,
// areas, accumulated areas, mesh areas and obtuse indices (collective).
double gh_shell_geometry_check(void *fixp, int is) {
  FixGipsyCoupling *fix = as_fix(fixp);
  TriMesh *m = fix->shells[is].mesh;
  const int nall = m->sizeLocal() + m->sizeGhost();
  auto snapshot = [&]() {
    std::vector<double> out;
    for (int i = 0; i < nall; i++) {
      for (int k = 0; k < 3; k++) out.push_back(m->center_(i)[k]);
      out.push_back(m->rBound_(i));
      for (int j = 0; j < 3; j++)
        for (int k = 0; k < 3; k++) {
          out.push_back(m->edgeVec_(i)[j][k]);
          out.push_back(m->edgeNorm_(i)[j][k]);
        }
      for (int j = 0; j < 3; j++) out.push_back(m->edgeLen_(i)[j]);
      for (int k = 0; k < 3; k++) out.push_back(m->surfaceNorm_(i)[k]);
      out.push_back(m->area_(i));
      out.push_back(m->areaAcc_(i));
      out.push_back(m->obtuseAngleIndex_(i));
    }
    for (int k = 0; k < 3; k++) out.push_back(m->areaMesh_(k));
    return out;
  };
  m->updateCenterRbound(0, nall);
  m->recalcLocalSurfProperties();
  m->recalcGhostSurfProperties();
  const std::vector<double> a = snapshot();
  for (int i = 0; i < nall; i++) {  // scramble, so that everything compared must be recomputed
    for (int k = 0; k < 3; k++) m->center_(i)[k] = m->surfaceNorm_(i)[k] = -7.0;
    for (int j = 0; j < 3; j++) {
      m->edgeLen_(i)[j] = -7.0;
      for (int k = 0; k < 3; k++) m->edgeVec_(i)[j][k] = m->edgeNorm_(i)[j][k] = -7.0;
    }
    m->rBound_(i) = m->area_(i) = m->areaAcc_(i) = -7.0;
    m->obtuseAngleIndex_(i) = -7;
  }
  for (int k = 0; k < 3; k++) m->areaMesh_(k) = -7.0;
  fix->fast_geometry(m);
  const std::vector<double> b = snapshot();
  double d = 0.0;
  for (size_t k = 0; k < a.size(); k++) d = std::max(d, std::fabs(a[k] - b[k]));
  MPI_Allreduce(MPI_IN_PLACE, &d, 1, MPI_DOUBLE, MPI_MAX, fix->world);
  return d;
}

// Per-element node positions as LIGGGHTS holds them, gathered by element id (collective).
void gh_shell_nodes(void *fixp, int is, double *out) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Shell &s = fix->shells[is];
  TriMesh *m = s.mesh;
  std::vector<double> buf(9 * s.ntri, 0.0);
  std::vector<int> cnt(s.ntri, 0);
  for (int e = 0; e < m->sizeLocal(); e++) {
    const int t = m->id(e);
    for (int j = 0; j < 3; j++)
      for (int k = 0; k < 3; k++) buf[9 * t + 3 * j + k] = m->node_(e)[j][k];
  }
  MPI_Allreduce(buf.data(), out, 9 * s.ntri, MPI_DOUBLE, MPI_SUM, fix->world);
}

}  // extern "C"
