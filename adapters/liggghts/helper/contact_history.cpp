// SPDX-License-Identifier: GPL-3.0-or-later
//
// Contact histories across a restore: the pair history (tangential springs) and the wall
// histories (mesh walls and primitive walls) of all atoms are gathered on every rank, and put
// back by the coupling fix at the next re-neighbour (pair) or the next step (meshes).
#include "gipsy_helper.h"

namespace gipsy {

// Wall contact histories: every mesh's FixContactHistoryMesh and every primitive wall's
// per-atom history (fix property/atom "history_<wall id>"), in fix-list order.
std::vector<FixContactHistoryMesh *> FixGipsyCoupling::mesh_histories() {
  std::vector<FixContactHistoryMesh *> out;
  for (int k = 0; k < modify->nfix; k++)
    if (FixContactHistoryMesh *h = dynamic_cast<FixContactHistoryMesh *>(modify->fix[k])) out.push_back(h);
  return out;
}

std::vector<FixPropertyAtom *> FixGipsyCoupling::primitive_histories() {
  std::vector<FixPropertyAtom *> out;
  for (int k = 0; k < modify->nfix; k++)
    if (std::strncmp(modify->fix[k]->id, "history_gp", 10) == 0)
      if (FixPropertyAtom *h = dynamic_cast<FixPropertyAtom *>(modify->fix[k])) out.push_back(h);
  return out;
}

// At the first step after a restore, after FixContactHistoryMesh::pre_force has sized the
// partner lists for the new mesh neighbour lists, put the saved mesh contacts in place.
void FixGipsyCoupling::pre_force(int) {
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

FixContactHistory *FixGipsyCoupling::pair_history() {
  return dynamic_cast<FixContactHistory *>(modify->find_fix_style_strict("contacthistory", 0));
}

// At the re-neighbour step after a restore: after LIGGGHTS moved the partner lists with the
// atoms (pre_exchange, exchange) and before the neighbour lists are built from them, put the
// saved lists in place for the atoms this rank owns now.
void FixGipsyCoupling::pre_neighbor() {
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

}  // namespace gipsy

using namespace gipsy;

extern "C" {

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

}  // extern "C"
