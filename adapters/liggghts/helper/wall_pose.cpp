// SPDX-License-Identifier: GPL-3.0-or-later
//
// A rigid wall's mesh put at a given pose (a restart amid moving walls): its element nodes written
// by element id, then its element geometry recomputed by LIGGGHTS' own routines. The move fix that
// drives the wall then continues from there; neighbour lists are rebuilt at the next step.
#include "gipsy_helper.h"

using namespace gipsy;

extern "C" {

// nodes: (ntri, 3, 3) by element id, the same on every rank. Returns 0, -1 if the fix is not a
// surface mesh, -2 if an element id is out of range (collective-free: each rank sets its own).
int gh_mesh_set_nodes(void *handle, const char *mesh_fix_id, int ntri, const double *nodes) {
  LAMMPS *lmp = as_lmp(handle);
  FixMeshSurface *fm = dynamic_cast<FixMeshSurface *>(lmp->modify->find_fix_id(mesh_fix_id));
  if (!fm) return -1;
  TriMesh *m = fm->triMesh();
  const int nall = m->sizeLocal() + m->sizeGhost();
  double ***node = m->node_.begin();
  for (int e = 0; e < nall; e++) {
    const int t = m->id(e);
    if (t < 0 || t >= ntri) return -2;
    for (int j = 0; j < 3; j++)
      for (int k = 0; k < 3; k++) node[e][j][k] = nodes[9 * t + 3 * j + k];
  }
  m->updateCenterRbound(0, nall);
  m->recalcLocalSurfProperties();
  m->recalcGhostSurfProperties();
  return 0;
}

}  // extern "C"
