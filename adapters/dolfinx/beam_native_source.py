# SPDX-License-Identifier: GPL-3.0-or-later
"""The C source of the beam's compiled Newton solve (:mod:`.beam_native` builds and loads it).

Kept as a Python string so that it ships with the package like any module (no package data).

One call, ``beam_newton(ctx)``, does a whole modified- (or full-) Newton solve of
:class:`~.newton.NewtonSolver` on a serial beam:

* the right-hand side ``-R(w)``: the packed coefficients gathered from the functions' arrays by
  index tables made once (every coefficient at the first iteration, the unknown's alone at the
  others), the FFCx kernel of the residual called cell by cell and its element vector added to
  ``b`` in dolfinx's order (``assemble_vector``'s sums, term for term), a Python callback for the
  lifting when ``g - w`` is not zero on a Dirichlet dof, then ``loads - b`` (or ``-b``) on the
  owned entries and ``g - w`` on the Dirichlet rows;
* the increment: PETSc's ``MatSolve`` with the kept factor (what ``KSPSolve`` of a ``preonly`` +
  LU KSP calls), or, when a new Jacobian is due, a Python callback that assembles and factorizes
  it and solves as the Python path does;
* the norms by PETSc's own ``VecNorm`` and ``VecDot`` (the same sums as petsc4py's calls);
* the increment applied (``w += du``) and the tests, rejections and refactorizations of
  :meth:`.NewtonSolver.solve`, in the same order.

Its elementwise arithmetic must not be contracted into fused multiply-adds (compiled with
``-ffp-contract=off``): it then gives numpy's and PETSc's results bit for bit.

``beam_point_forces(ctx)`` scatters the point forces (:meth:`.beam_model.BeamModel.point_load_values`),
``beam_newmark(...)`` is the Newmark update of :class:`.beam_step._FastDynamicStep`, and
``beam_finish(ctx)`` the end of step of :meth:`.beam_model.BeamModel.finish_step` (the FFCx kernels
of its expressions called cell by cell: ``exp(psi)`` at the nodes, the updated rotations and
curvatures at the quadrature points; the rates turned by ``exp(psi)``), the same operations in the
same order.
"""

SOURCE = r"""
#include <stdint.h>
#include <string.h>
#include <math.h>

typedef void (*kernel_fn)(double *, const double *, const double *, const double *, const int *,
                          const uint8_t *);
typedef int (*vec_norm_fn)(void *, int, double *);
typedef int (*vec_dot_fn)(void *, void *, double *);
typedef int (*mat_solve_fn)(void *, void *, void *);
typedef int (*callback_fn)(int64_t);

/* every field 8 bytes wide: the ctypes Structure of beam_native.py has them in this order */
typedef struct {
  int64_t n, n_owned, n_cells, n_cell_dofs, cstride, ncoord;
  kernel_fn kernel;
  const int64_t *cell_dofs;
  const double *coords;
  double *coeffs, *elem;
  int64_t n_w;
  const int64_t *w_dst, *w_src;
  int64_t n_other;
  const int64_t *o_dst, *o_src, *o_arr;
  double **arrays;
  int64_t n_const;
  const int64_t *c_src, *c_arr;
  double **const_arrays;
  double *constants;
  double *x, *b, *du, *backup;
  int64_t n_bc;
  const int64_t *bc;
  const double *g_bc;
  double *gw_bc;
  const double *loads;
  void *vec_b, *vec_du, *factor;
  vec_norm_fn vec_norm;
  vec_dot_fn vec_dot;
  mat_solve_fn mat_solve;
  callback_fn callback;
  double rtol, etol, atol, eatol, refactor_rate, reject_rate, divergence_limit;
  int64_t max_it, modified, factored;
  double e_scale;
  int64_t iterations, factorizations, n_residual, n_solve, n_hist;
  double *hist;
  int64_t petsc_error;
} beam_ctx;

enum { CONVERGED = 0, MAX_IT = 1, NOT_FINITE = 2, GREW = 3, CALLBACK = 4, PETSC = 5 };
enum { CB_SOLVE = 1, CB_LIFT = 2 };

static int assemble(beam_ctx *c, int first) {
  int64_t i, j, e;
  if (first) {
    for (i = 0; i < c->n_other; ++i) c->coeffs[c->o_dst[i]] = c->arrays[c->o_arr[i]][c->o_src[i]];
    for (i = 0; i < c->n_const; ++i) c->constants[i] = c->const_arrays[c->c_arr[i]][c->c_src[i]];
  }
  for (i = 0; i < c->n_w; ++i) c->coeffs[c->w_dst[i]] = c->x[c->w_src[i]];
  int lift = 0;
  for (i = 0; i < c->n_bc; ++i) {
    c->gw_bc[i] = c->g_bc[i] - c->x[c->bc[i]];
    if (c->gw_bc[i] != 0.0) lift = 1;
  }
  double *b = c->b;
  memset(b, 0, (size_t)c->n * sizeof(double));
  const int64_t nd = c->n_cell_dofs;
  for (e = 0; e < c->n_cells; ++e) {
    memset(c->elem, 0, (size_t)nd * sizeof(double));
    c->kernel(c->elem, c->coeffs + e * c->cstride, c->constants, c->coords + e * c->ncoord, NULL, NULL);
    const int64_t *dofs = c->cell_dofs + e * nd;
    for (j = 0; j < nd; ++j) b[dofs[j]] += c->elem[j];
  }
  if (lift && c->callback(CB_LIFT) != 0) return CALLBACK;
  if (c->loads) {
    for (i = 0; i < c->n_owned; ++i) b[i] = c->loads[i] - b[i];
  } else {
    for (i = 0; i < c->n_owned; ++i) b[i] = -b[i];
  }
  for (i = 0; i < c->n_bc; ++i) b[c->bc[i]] = c->gw_bc[i];
  c->n_residual += 1;
  return 0;
}

int beam_newton(beam_ctx *c) {
  int64_t k, i;
  int refactor = (!c->modified) || (!c->factored);
  int has_prev = 0, has_first = 0;
  double prev = 0.0, du0 = 0.0, e0 = 0.0;
  c->factorizations = 0;
  c->n_hist = 0;
  c->iterations = 0;
  memcpy(c->backup, c->x, (size_t)c->n * sizeof(double));
  for (k = 0; k < c->max_it; ++k) {
    int rc = assemble(c, k == 0);
    if (rc) return rc;
    if (refactor) {
      if (c->callback(CB_SOLVE) != 0) return CALLBACK;  /* assembles, factorizes, solves */
      c->factored = 1;
      c->factorizations += 1;
    } else {
      c->petsc_error = c->mat_solve(c->factor, c->vec_b, c->vec_du);
      if (c->petsc_error) return PETSC;
      c->n_solve += 1;
    }
    double dnorm = 0.0, dot = 0.0;
    c->petsc_error = c->vec_norm(c->vec_du, 1 /* NORM_2 */, &dnorm);
    if (!c->petsc_error) c->petsc_error = c->vec_dot(c->vec_du, c->vec_b, &dot);
    if (c->petsc_error) return PETSC;
    double energy = fabs(dot);
    double *h = c->hist + 4 * c->n_hist;
    h[0] = dnorm; h[1] = energy; h[2] = refactor ? 1.0 : 0.0; h[3] = 0.0;
    c->n_hist += 1;
    int finite = isfinite(dnorm) && isfinite(energy);
    int grew = has_prev && dnorm > c->reject_rate * prev;
    if (c->modified && !refactor && (!finite || grew)) {
      h[3] = 1.0;  /* rejected: the state is kept, the iteration redone with a new Jacobian */
      refactor = 1;
      continue;
    }
    if (!finite) return NOT_FINITE;
    if (!has_first) {
      du0 = dnorm; e0 = energy; has_first = 1;
      if (energy > c->e_scale) c->e_scale = energy;
    }
    if (dnorm > c->divergence_limit * (du0 > c->atol ? du0 : c->atol)) return GREW;
    for (i = 0; i < c->n; ++i) c->x[i] += c->du[i];
    int ok_du = dnorm <= c->atol || (k > 0 && dnorm <= c->rtol * du0);
    int ok = ok_du && (energy <= c->eatol || (k > 0 && energy <= c->etol * e0)
                       || (k > 0 && dnorm <= c->atol && energy <= c->etol * c->e_scale));
    if (ok) {
      c->iterations = k + 1;
      return CONVERGED;
    }
    if (c->modified) {
      double rate = (has_prev && prev != 0.0) ? dnorm / prev : 0.0;
      refactor = has_prev && rate > c->refactor_rate;
    }
    prev = dnorm;
    has_prev = 1;
  }
  return MAX_IT;
}

/* the end of a step (BeamModel.finish_step): exp(psi) at the nodes, the rates carried to the new
   frame, the multiplicative update of the quadrature-point history, psi = 0 */
typedef struct {
  int64_t n_expr, n_cells, ncoord;
  const double *coords;
  const int64_t *kernels, *cstride, *vsize, *n_gather;
  double **coeffs, **values, **constants;
  int64_t **g_dst, **g_src, **g_arr;
  double **arrays;
  int64_t n_nodes;
  const int64_t *r_source;
  double *R, *v, *a;
  int64_t n_copy;
  const int64_t *cp_dst, *cp_dst_arr, *cp_src, *cp_src_expr;
  double **dst_arrays;
  double *w, *Q;
} finish_ctx;

void beam_finish_eval(finish_ctx *f, int64_t j) {
  int64_t i, e;
  double *coeffs = f->coeffs[j], *values = f->values[j];
  const int64_t *dst = f->g_dst[j], *src = f->g_src[j], *arr = f->g_arr[j];
  for (i = 0; i < f->n_gather[j]; ++i) coeffs[dst[i]] = f->arrays[arr[i]][src[i]];
  kernel_fn kernel = (kernel_fn)(uintptr_t)f->kernels[j];
  const int64_t vs = f->vsize[j], cs = f->cstride[j];
  for (e = 0; e < f->n_cells; ++e) {
    memset(values + e * vs, 0, (size_t)vs * sizeof(double));
    kernel(values + e * vs, coeffs + e * cs, f->constants[j], f->coords + e * f->ncoord, NULL, NULL);
  }
}

static void transport(const double *R, double *r6, int64_t n) {
  for (int64_t k = 0; k < n; ++k) {
    double *r = r6 + 6 * k + 3;
    const double *Q = R + 9 * k;
    /* the order of numpy's einsum("nij,nj->ni") on this layout: (j=0 + j=2) + j=1 */
    double o0 = (Q[0] * r[0] + Q[2] * r[2]) + Q[1] * r[1];
    double o1 = (Q[3] * r[0] + Q[5] * r[2]) + Q[4] * r[1];
    double o2 = (Q[6] * r[0] + Q[8] * r[2]) + Q[7] * r[1];
    r[0] = o0; r[1] = o1; r[2] = o2;
  }
}

void beam_finish(finish_ctx *f) {
  int64_t i, j;
  beam_finish_eval(f, 0);
  const double *v0 = f->values[0];
  for (i = 0; i < f->n_nodes; ++i)
    for (j = 0; j < 9; ++j) f->R[9 * i + j] = v0[9 * f->r_source[i] + j];
  if (f->v) {
    transport(f->R, f->v, f->n_nodes);
    transport(f->R, f->a, f->n_nodes);
  }
  for (j = 1; j < f->n_expr; ++j) beam_finish_eval(f, j);  /* all from the old history */
  for (i = 0; i < f->n_copy; ++i)
    f->dst_arrays[f->cp_dst_arr[i]][f->cp_dst[i]] = f->values[f->cp_src_expr[i]][f->cp_src[i]];
  for (i = 0; i < f->n_nodes; ++i) f->w[6 * i + 3] = f->w[6 * i + 4] = f->w[6 * i + 5] = 0.0;
  if (f->Q) {  /* Q_nodes = R Q_nodes, in numpy matmul's order: (k=0 + k=1) + k=2 */
    for (i = 0; i < f->n_nodes; ++i) {
      const double *A = f->R + 9 * i;
      double *B = f->Q + 9 * i, out[9];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          out[3 * r + c] = (A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c]) + A[3 * r + 2] * B[6 + c];
      memcpy(B, out, sizeof out);
    }
  }
}

/* the point forces of BeamModel.point_load_values: buf = 0, then for each set of points (the ends,
   then the contact points) buf[rows] += force[cols] * weights, term by term (AxisPoints.add_forces) */
typedef struct {
  int64_t n_buf;
  double *buf;
  int64_t n_sets;
  const int64_t *n_terms;
  int64_t **rows, **cols;
  double **weights, **force;
  const double *moment, *any_force;  /* the contact moments and forces, tested for a non-zero */
  int64_t n_moment, n_any_force;
} forces_ctx;

static int any_nonzero(const double *x, int64_t n) {
  for (int64_t i = 0; i < n; ++i)
    if (x[i] != 0.0) return 1;
  return 0;
}

void beam_point_forces(forces_ctx *f);

/* point_load_values(new_solve=True): bit 0, a point moment is on; bit 1, a point load is on; the
   forces scattered when only forces are on */
int64_t beam_point_loads(forces_ctx *f, int64_t end_moment_on, int64_t end_on) {
  int64_t moments = end_moment_on || any_nonzero(f->moment, f->n_moment);
  int64_t loads = end_on || moments || any_nonzero(f->any_force, f->n_any_force);
  if (loads && !moments) beam_point_forces(f);
  return moments | (loads << 1);
}

void beam_point_forces(forces_ctx *f) {
  memset(f->buf, 0, (size_t)f->n_buf * sizeof(double));
  for (int64_t s = 0; s < f->n_sets; ++s) {
    const int64_t *rows = f->rows[s], *cols = f->cols[s];
    const double *w = f->weights[s], *force = f->force[s];
    for (int64_t i = 0; i < f->n_terms[s]; ++i) f->buf[rows[i]] += force[cols[i]] * w[i];
  }
}

/* a = c0 (w - wn) - c1 vn - c2 an;  vn += cv0 an + cv1 a;  an = a  (_FastDynamicStep.step) */
void beam_newmark(int64_t n, const double *coef, const double *w, const double *wn, double *vn,
                  double *an) {
  const double c0 = coef[0], c1 = coef[1], c2 = coef[2], cv0 = coef[3], cv1 = coef[4];
  for (int64_t i = 0; i < n; ++i) {
    double a = w[i] - wn[i];
    a *= c0;
    a -= vn[i] * c1;
    a -= an[i] * c2;
    double t = an[i] * cv0;
    t += a * cv1;
    vn[i] += t;
    an[i] = a;
  }
}
"""
