# SPDX-License-Identifier: GPL-3.0-or-later
"""C source of the chunked plain staggered step (:mod:`gipsy_cosim.fused`), compiled at run time.

``fused_step(ctx, phase)`` does, for one coupling step, everything of
:meth:`StaggeredCoupling._plain_step <gipsy_cosim.coupling.StaggeredCoupling._plain_step>` but the
structures' own solves, which Python calls between two calls (the structures' Newton solves are
already compiled; what they keep in Python is their own):

- phase 0 (before a step): the quick sleep test (a structure that might sleep ends the chunk: the
  manager's reach test decides), the DEM log state (a step whose log must open or close ends the
  chunk), the applied load copied from the buffer and taken into the structure's point loads
  (``take_loads``: a copy, or the end load of a mean with the impulse weight);
- phase 1 (after the structures' solves): the surface state into the buffers through the
  structures' sparse point maps (``PointMap``'s sums), the chord velocities, the DEM's one
  helper call through its function pointer, the loads into the accumulators, the commit (the
  finite test, the interface work of ``InterfaceBuffer.commit_step``, the moves to the step's
  start), the step's records; then phase 0 of the next step unless the chunk is done.

Every sum is the one of the Python path, term for term (compiled with ``-ffp-contract=off``): the
work is numpy's pairwise sum of ``add.reduce`` over the flat array, the resultant force numpy's sum
over axis 0 (row by row from the first row); the module checks both against numpy once.
Returns a status (``FUSED_*`` below). Stage clocks (``CLOCK_MONOTONIC``): structure (between the
phases), exchange (the point maps), DEM (the helper call).
"""

SOURCE = r"""
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

enum { FUSED_STEP = 0, FUSED_DONE = 1, FUSED_PYTHON = 2, FUSED_DIVERGED = 3, FUSED_DEM_BAD = 4 };

typedef int (*dem_fn)(void *, int, int, int, const int *, const double *, int *, double *, int);

typedef struct {
  int64_t n, rot;
  double *x0, *x1, *v0, *v1, *w0, *w1, *force, *moment, *acc_force, *acc_moment, *applied_prev;
  double *applied, *chord, *dem_force, *dem_moment;
  int64_t slot;
  double *load_force, *load_moment, *scratch;
  int64_t mean_in;
  double keep, gamma;
  int32_t *d_ptr, *d_col;
  double *d_val;
  int32_t *s_ptr, *s_col;
  double *s_val;
  double *disp, *vel, *reference;
  int64_t want_w, mean_work;
  double work, loaded_until;
  int64_t needs_first, solves;
  double *rec_force, *rec_moment, *totals;
} fused_link;

typedef struct {
  int64_t n_links;
  fused_link *links;
  void *dem, *fix;
  int64_t dem_steps, interpolate, end_of_step;
  int *write;
  double *box;
  int *bad;
  double *works, *work_acc;
  int64_t n_slots, log_every, logging, quiet_ok, dem_count;
  double dem_time, dem_dt, dt;
  int64_t step, sleep_test;
  double rest_velocity;
  int64_t k, done, failed_link, quiet;
  double t_structure, t_exchange, t_dem, mark;
} fused_ctx;

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* numpy's pairwise sum of a contiguous block */
static double pairwise(const double *a, int64_t n) {
  if (n < 8) {
    double r = 0.0;
    for (int64_t i = 0; i < n; i++) r += a[i];
    return r;
  }
  if (n <= 128) {
    double r[8];
    for (int j = 0; j < 8; j++) r[j] = a[j];
    int64_t i;
    for (i = 8; i < n - (n % 8); i += 8)
      for (int j = 0; j < 8; j++) r[j] += a[i + j];
    double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; i++) res += a[i];
    return res;
  }
  int64_t n2 = n / 2;
  n2 -= n2 % 8;
  return pairwise(a, n2) + pairwise(a + n2, n - n2);
}

/* add.reduce of a contiguous array: the identity +0, plus the pairwise sum */
double fused_pairwise(const double *a, int64_t n) { return 0.0 + pairwise(a, n); }

/* numpy's sum over axis 0 of a contiguous (n, 3) array: from +0, row by row */
void fused_column_sum(const double *a, int64_t n, double *out) {
  for (int j = 0; j < 3; j++) out[j] = 0.0;
  for (int64_t i = 0; i < n; i++)
    for (int j = 0; j < 3; j++) out[j] += a[3 * i + j];
}

static int finite(const double *a, int64_t n) {
  for (int64_t i = 0; i < n; i++)
    if (!isfinite(a[i])) return 0;
  return 1;
}

static int nonzero(const double *a, int64_t n) { /* logical_or.reduce: NaN counts */
  for (int64_t i = 0; i < n; i++)
    if (a[i] != 0.0) return 1;
  return 0;
}

/* PointMap's CSR product: y_i = 0 + N_0 f_0 + N_1 f_1 + ... in the stored order */
static void csr(const int32_t *ptr, const int32_t *col, const double *val, int64_t rows, const double *x,
                double *y) {
  for (int64_t i = 0; i < rows; i++) {
    double s = 0.0;
    for (int32_t jj = ptr[i]; jj < ptr[i + 1]; jj++) s += val[jj] * x[col[jj]];
    y[i] = s;
  }
}

static int64_t want_log(const fused_ctx *c) {
  const int64_t k = c->log_every, s = c->dem_count, n = c->dem_steps;
  return k <= 0 || (s + n) / k > s / k;
}

static int before(fused_ctx *c) {
  const double t = (double)c->step * c->dt;
  const double rv = c->rest_velocity;
  for (int64_t l = 0; l < c->n_links; l++) {
    const fused_link *L = &c->links[l];
    const int forced = t < L->loaded_until || (L->needs_first && L->solves == 0);
    if (forced || !c->sleep_test) continue;
    if (L->n == 0) return FUSED_PYTHON;
    const int64_t m = 3 * L->n;
    int moving = 0;
    for (int64_t i = 0; i < m && !moving; i++) {
      const double v = L->v1[i];
      if (!(v <= rv && -v <= rv)) moving = 1;
    }
    if (!moving && !nonzero(L->force, m) && !nonzero(L->applied_prev, m)) return FUSED_PYTHON;
  }
  const int64_t want = want_log(c);
  if (!(want == c->logging || (!want && c->log_every > 0 && c->quiet_ok))) return FUSED_PYTHON;
  for (int64_t l = 0; l < c->n_links; l++) {
    const fused_link *L = &c->links[l];
    const int64_t m = 3 * L->n;
    if (!finite(L->force, m) || (L->load_moment && !finite(L->moment, m))) return FUSED_PYTHON;
  }
  c->quiet = !want;
  for (int64_t l = 0; l < c->n_links; l++) {
    fused_link *L = &c->links[l];
    const int64_t m = 3 * L->n;
    memcpy(L->applied, L->force, (size_t)m * sizeof(double));
    const double *src[2] = {L->applied, L->load_moment ? L->moment : 0};
    double *dst[2] = {L->load_force, L->load_moment};
    for (int p = 0; p < 2; p++) {
      if (!src[p]) continue;
      if (!L->mean_in) {
        memcpy(dst[p], src[p], (size_t)m * sizeof(double));
      } else {
        for (int64_t i = 0; i < m; i++) dst[p][i] *= L->keep;
        for (int64_t i = 0; i < m; i++) L->scratch[i] = src[p][i] / L->gamma;
        for (int64_t i = 0; i < m; i++) dst[p][i] += L->scratch[i];
      }
    }
    if (L->rec_force) memcpy(L->rec_force + c->done * m, L->applied, (size_t)m * sizeof(double));
    if (L->rec_moment) memcpy(L->rec_moment + c->done * m, L->moment, (size_t)m * sizeof(double));
  }
  c->mark = now();
  return FUSED_STEP;
}

static int after(fused_ctx *c) {
  const double t0 = now();
  c->t_structure += t0 - c->mark;
  for (int64_t l = 0; l < c->n_links; l++) {
    fused_link *L = &c->links[l];
    const int64_t m = 3 * L->n;
    csr(L->d_ptr, L->d_col, L->d_val, m, L->disp, L->x1);
    for (int64_t i = 0; i < m; i++) L->x1[i] += L->reference[i];
    csr(L->d_ptr, L->d_col, L->d_val, m, L->vel, L->v1);
    if (L->want_w) csr(L->s_ptr, L->s_col, L->s_val, m, L->vel, L->w1);
  }
  const double t1 = now();
  c->t_exchange += t1 - t0;
  for (int64_t s = 0; s < c->n_slots; s++) c->write[s] = 0;
  const double span = c->dt;
  for (int64_t l = 0; l < c->n_links; l++) {
    fused_link *L = &c->links[l];
    const int64_t m = 3 * L->n;
    for (int64_t i = 0; i < m; i++) L->chord[i] = L->x1[i] - L->x0[i];
    for (int64_t i = 0; i < m; i++) L->chord[i] = L->chord[i] / span;
    c->write[L->slot] = 1;
  }
  const double t2 = now();
  const int rc = ((dem_fn)c->dem)(c->fix, (int)c->dem_steps, (int)c->interpolate, (int)c->end_of_step,
                                  c->write, c->box, c->bad, c->works, (int)c->quiet);
  const double t3 = now();
  c->t_dem += t3 - t2;
  if (rc < 0) return FUSED_DEM_BAD;
  c->dem_time += (double)c->dem_steps * c->dem_dt;
  c->dem_count += c->dem_steps;
  for (int64_t s = 0; s < c->n_slots; s++) c->work_acc[s] += c->works[s];
  for (int64_t l = 0; l < c->n_links; l++) {
    fused_link *L = &c->links[l];
    const int64_t m = 3 * L->n;
    for (int64_t i = 0; i < m; i++) L->acc_force[i] = L->dem_force[i] + 0.0;
    if (L->dem_moment)
      for (int64_t i = 0; i < m; i++) L->acc_moment[i] = L->dem_moment[i] + 0.0;
    else
      for (int64_t i = 0; i < m; i++) L->acc_moment[i] = 0.0;
  }
  for (int64_t l = 0; l < c->n_links; l++) {
    fused_link *L = &c->links[l];
    const int64_t m = 3 * L->n;
    if (!finite(L->acc_force, m) || !finite(L->x1, m)) {
      c->failed_link = l;
      return FUSED_DIVERGED;
    }
    double dw = 0.0;
    double *tmp = L->scratch;
    if (L->mean_work) {
      if (nonzero(L->applied, m)) {
        for (int64_t i = 0; i < m; i++) tmp[i] = L->x1[i] - L->x0[i];
        for (int64_t i = 0; i < m; i++) tmp[i] = L->applied[i] * tmp[i];
        dw = fused_pairwise(tmp, m);
      }
    } else if (nonzero(L->applied_prev, m) || nonzero(L->applied, m)) {
      for (int64_t i = 0; i < m; i++) {
        const double a = 0.5 * (L->applied_prev[i] + L->applied[i]);
        tmp[i] = a * (L->x1[i] - L->x0[i]);
      }
      dw = fused_pairwise(tmp, m);
    }
    memcpy(L->applied_prev, L->applied, (size_t)m * sizeof(double));
    L->work += dw;
    memcpy(L->x0, L->x1, (size_t)m * sizeof(double));
    memcpy(L->v0, L->v1, (size_t)m * sizeof(double));
    memcpy(L->w0, L->w1, (size_t)m * sizeof(double));
    memcpy(L->force, L->acc_force, (size_t)m * sizeof(double));
    memcpy(L->moment, L->acc_moment, (size_t)m * sizeof(double));
    L->solves += 1;
    if (L->totals) fused_column_sum(L->force, L->n, L->totals + 3 * c->done);
  }
  c->step += 1;
  c->done += 1;
  return c->done == c->k ? FUSED_DONE : before(c);
}

/* phase 0: before the first step of a chunk; 1: after the structures' solves (then the next step's
   phase 0). */
int fused_step(fused_ctx *c, int64_t phase) { return phase == 0 ? before(c) : after(c); }

/* the structs' layout, for the module's check against its ctypes mirrors */
void fused_layout(int64_t *o) {
  o[0] = (int64_t)sizeof(fused_link);
  o[1] = (int64_t)sizeof(fused_ctx);
  o[2] = (int64_t)offsetof(fused_link, totals);
  o[3] = (int64_t)offsetof(fused_ctx, mark);
}
"""
