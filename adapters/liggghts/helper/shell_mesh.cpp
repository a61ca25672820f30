// SPDX-License-Identifier: GPL-3.0-or-later
//
// A shell's LIGGGHTS mesh: made deformable before the first run, its nodes and nodal velocities
// written at each step, its element geometry recomputed (LIGGGHTS' routines, or the helper's:
// mesh_geometry.cpp) and its edge/corner activity refreshed by LIGGGHTS' own rule when the shape
// may have changed it (the test: activity.cpp); and two checks: both geometry routines compared,
// and the nodes read back as LIGGGHTS holds them.
#include "gipsy_helper.h"

namespace gipsy {

// Write the current node positions (and nodal velocities) into the mesh's local and ghost
// elements, recompute their geometry (LIGGGHTS' routines, or the helper's: mesh_geometry.cpp),
// and refresh the edge/corner activity if the shape may have changed it (activity.cpp).
void FixGipsyCoupling::apply_shell(Shell &sh) {
  const double t0 = now();
  TriMesh *m = sh.mesh;
  const int nall = m->sizeLocal() + m->sizeGhost();
  BoundingBox &box = m->bbox_;  // MultiNodeMesh::updateGlobalBoundingBox: local elements' nodes
  box.reset();
  if (exact_geometry) {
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
        if (e < m->sizeLocal()) box.extendToContain(node[e][j]);
      }
    }
    m->updateCenterRbound(0, nall);
    m->recalcLocalSurfProperties();
    m->recalcGhostSurfProperties();
  } else {
    fast_geometry(m, &sh);  // nodes, velocities and bounding box in the same pass
  }
  box.extendToParallel(m->world);
  if (sh.has_belt) add_belt(sh);  // on top of the nodal velocities, at the new normals
  sh.shaped = true;
  const double t1 = now();
  timers[0] += t1 - t0;
  if (activity_may_change(sh)) refresh_activity(sh);
  for (int e = 0; e < nall; e++) {
    const int t = m->id(e);
    for (int j = 0; j < 3; j++) {
      m->edgeActive(e)[j] = sh.edge_active[3 * t + j];
      m->cornerActive(e)[j] = sh.corner_active[3 * t + j];
    }
  }
  timers[1] += now() - t1;
}

// LIGGGHTS' own rule (SurfaceMesh::handleSharedEdge / handleCorner), applied to the current shape
// over the whole shell; then the shape is kept as the reference of the next activity_may_change
// (activity.cpp). sh.normal: the normals of this shape (until the next refresh).
void FixGipsyCoupling::refresh_activity(Shell &sh) {
  const double curv = sh.mesh->curvature_;
  for (int t = 0; t < sh.ntri; t++) current_normal(sh, t, &sh.normal[3 * t]);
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
  keep_activity_reference(sh);
}

}  // namespace gipsy

using namespace gipsy;

extern "C" {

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
