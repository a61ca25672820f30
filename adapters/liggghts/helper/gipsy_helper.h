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
// The files, all compiled by one g++ call into one library (gipsy_liggghts/helper.py):
//   gipsy_helper.h       this header: the LIGGGHTS headers, the beam/shell state, the fix class
//   fix.cpp              the fix's step hooks: structure motion, drag, load accumulation
//   shell_mesh.cpp       a shell's LIGGGHTS mesh: nodes written, geometry, edge/corner activity
//   mesh_geometry.cpp    a moving mesh's element geometry, LIGGGHTS' formulas, 8 elements at a time
//   activity.cpp         whether a new shape may change the edge/corner activity (else no refresh)
//   one_sided.cpp        one-sided faces: contacts from behind a face are taken out again
//   contact_history.cpp  pair and wall contact histories: save, and restore at the next step
//   fix_api.cpp          the C interface of the fix: create, register beams/shells, advance, loads
//   atoms.cpp            the C interface of atoms by tag
//   screens.cpp          the C interface of the screen files: line-buffered tees, exit report
//   energy.cpp           the DEM's energy books: contact energy, work of contact forces and drag
//   coupled_step.cpp     surfaces bound to caller-owned arrays; one call: write, run, read loads
// Only the extern "C" gh_* functions are exported; everything else is hidden in namespace gipsy.
//
// LIGGGHTS keeps mesh nodes, surface properties and per-contact data in protected members with no
// accessor, so this header opens them up with the preprocessor (the layout of the classes does not
// change). Every exported function that communicates is collective on the engine's communicator.
#ifndef GIPSY_HELPER_H
#define GIPSY_HELPER_H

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
#include <unordered_map>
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

namespace gipsy __attribute__((visibility("hidden"))) {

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
  std::vector<double> normal;            // ntri*3, at the last activity refresh (now: current_normal)
  bool shaped = false;                   // a shape was applied to the mesh (apply_shell)
  std::vector<char> edge_active, corner_active;  // ntri*3, global
  // the shape at the last activity refresh (activity.cpp): node positions (empty before the first),
  // each triangle's (x1 - x0) x (x2 - x0) and 1 / its squared length, 1 / |edge|^2 of its edges
  // (j, j+1), and how far in angle [rad] the closest dihedral and the closest pair of edge
  // directions at a node with an active edge were from the threshold
  std::vector<double> act_x, act_cross, act_inv_cross2, act_inv_len2;
  double act_edge_margin = 0.0, act_corner_margin = 0.0;
  long long refreshes = 0;  // activity refreshes done
  std::vector<double> force;             // accumulated nodal forces, nnodes*3
  std::vector<double> f_prev, f_cur;     // nodal forces at the previous / this step
  std::vector<double> force_end;         // sum of the end-of-step nodal forces
  double work = 0.0;
  bool moving = false;       // a new target was set for this advance
  double applied = -1.0;     // interpolation parameter of the shape now in LIGGGHTS
  // one-sided faces (one_sided.cpp): face of each triangle (-1: two-sided; empty: all two-sided),
  // and the side each particle in contact with a face came from, by (tag, face): 1 front, 0 behind
  std::vector<int> face;
  std::unordered_map<long long, char> side, side_next;
  // a belt (belts.cpp): the surface velocity added to the nodal velocities at every update
  double belt[3] = {0.0, 0.0, 0.0};
  bool has_belt = false;
};

// A coupling surface bound to arrays its caller owns (coupled_step.cpp): the targets are read
// from x, v, w and the mean loads written into force, moment at every coupled advance.
struct Bound {
  int kind = 0;   // 0 beam, 1 shell
  int index = 0;  // into beams or shells
  const double *x = nullptr, *v = nullptr, *w = nullptr;  // count*3 each (w: beams only, may be null)
  double *force = nullptr, *moment = nullptr;             // count*3 (moment: beams only, may be null)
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

// The coupling fix. Its state is set through fix_api.cpp; its hooks are defined in fix.cpp
// (motion, drag, loads), shell_mesh.cpp (the mesh of a shell) and contact_history.cpp (restore).
class FixGipsyCoupling : public Fix {
 public:
  std::vector<Beam> beams;
  std::vector<Shell> shells;
  int nsteps = 1, step = 0, nacc = 0;
  bool interpolate = true;
  int drag_law = 0;  // 0 none, 1 linear, 2 quadratic
  double drag_coeff = 0.0;
  int particle_groupbit = 0;
  double timers[4] = {0, 0, 0, 0};  // seconds: set nodes + geometry, activity, rebuild check, loads
  bool exact_geometry = false;  // true: LIGGGHTS' own (slower) geometry routines
  bool always_refresh = false;  // true: refresh edge/corner activity at every update (no test)

  static double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }

  // fix.cpp
  FixGipsyCoupling(LAMMPS *lmp, int narg, char **arg);
  void fatal(const char *file, int line, const char *msg);
  int setmask() override;
  double alpha() const;
  void initial_integrate(int) override;
  void post_force(int) override;
  void setup(int) override;
  void end_of_step() override;
  void current_beam(Beam &b, std::vector<double> &fo, std::vector<double> &to);
  void current_shell(Shell &sh, std::vector<double> &out);

  // shell_mesh.cpp
  void apply_shell(Shell &sh);
  void refresh_activity(Shell &sh);

  // mesh_geometry.cpp
  void fast_geometry(TriMesh *m, const Shell *sh = nullptr);

  // activity.cpp
  bool activity_may_change(Shell &sh);
  void keep_activity_reference(Shell &sh);

  // belts.cpp
  void add_belt(Shell &sh);
  double belt_power();

  // cohesion_energy.cpp: the (negative) energy of LIGGGHTS' cohesion sjkr in a contact [J], of a
  // pair of spheres at centre distance r, or of a sphere whose centre is r from a wall
  static double cohesion_pair(double kc, double r, double ri, double rj);
  static double cohesion_wall(double kc, double r, double ri);

  // one_sided.cpp
  void one_sided(Shell &sh);
  bool behind(const Shell &sh, int i, int t) const;

  // contact_history.cpp
  std::vector<FixContactHistoryMesh *> mesh_histories();
  std::vector<FixPropertyAtom *> primitive_histories();
  FixContactHistory *pair_history();
  void pre_force(int) override;
  void pre_neighbor() override;

  // saved wall history, same on all ranks: ints = entries (kind, fix index, tag, n, dnum, n ids),
  // values = n * dnum per entry
  std::vector<int> wall_pending_i;
  std::vector<double> wall_pending_d;
  bool wall_pending = false;

  // Pair contact history (tangential springs) saved by gh_history_save, identical on all ranks:
  // ints = [dnum, (tag, n, n partner tags)...], values = n * dnum per atom, in the same order.
  std::vector<int> hist_i, pending_i;
  std::vector<double> hist_d, pending_d;
  bool history_pending = false;

  // coupled_step.cpp: bound surfaces, and the seconds of the coupled advances by part
  // [surface update, LIGGGHTS' steps, load read] (this rank)
  std::vector<Bound> bound;
  double step_timers[3] = {0, 0, 0};

  // energy.cpp: the energy books (switched on by gh_energy_setup)
  struct EnergyWall {
    FixContactPropertyAtomWall *primitive = nullptr;  // a primitive wall's contacts, or
    FixMeshSurface *mesh = nullptr;                   // a mesh (its contacts: meshforceContactStress)
    int law = 0;     // 0 none, 1 Hertz, 2 penalty
    int type = 0;    // the wall's atom type
    bool moving = false;
  };
  const Shell *shell_of(const FixMeshSurface *m) const;
  bool energy_on = false;
  int energy_groupbit = 0, pair_law = 0, energy_ntypes = 0;
  double gravity[3] = {0, 0, 0};
  std::vector<double> hertz_coef, penalty_coef;  // (ntypes + 1)^2 by type pair
  std::vector<double> cohesion_coef;             // k_c by type pair, (ntypes + 1)^2, or empty
  std::vector<EnergyWall> energy_walls;
  std::vector<double> drag_force;  // the drag this step, 3 per local atom (post_force)
  double works[3] = {0, 0, 0};     // this rank's sums: contact on particles, drag, moving walls [J]
  double p_prev[3] = {0, 0, 0};    // their powers at the last step [W]
  void energy_powers(double *p);
  void energy_setup();
  void energy_step();
  void contact_energy(double *out);
};

// The unit normal of a shell's triangle t in the shape last applied to the mesh (zero before the
// first: what the one-sided faces have always seen then), by the activity rule's formula.
inline void current_normal(const Shell &sh, int t, double *out) {
  if (!sh.shaped) {
    out[0] = out[1] = out[2] = 0.0;
    return;
  }
  const int *n = &sh.tri[3 * t];
  double e1[3], e2[3], nn[3];
  sub3(&sh.x[3 * n[1]], &sh.x[3 * n[0]], e1);
  sub3(&sh.x[3 * n[2]], &sh.x[3 * n[0]], e2);
  cross3(e1, e2, nn);
  const double l = std::sqrt(dot3(nn, nn));
  for (int k = 0; k < 3; k++) out[k] = nn[k] / l;
}

inline FixGipsyCoupling *as_fix(void *p) { return static_cast<FixGipsyCoupling *>(p); }
inline LAMMPS *as_lmp(void *p) { return static_cast<LAMMPS *>(p); }

}  // namespace gipsy

#endif  // GIPSY_HELPER_H
