// SPDX-License-Identifier: GPL-3.0-or-later
//
// One call per coupling step: the surfaces' new targets are read from arrays the caller owns
// (bound once, by pointer), LIGGGHTS runs the step's DEM steps, and the mean loads over them go
// back into the caller's arrays. It does what gh_beam_set / gh_shell_set, gh_fix_begin, a `run`
// command, gh_fix_end and gh_beam_loads / gh_shell_loads do one by one, with the same arithmetic,
// and times its three parts with steady_clock accumulators (gh_coupled_timers).
#include "gipsy_helper.h"
#include "input.h"
#include "integrate.h"
#define private public  // Output::restart_flag (read only, as gipsy_helper.h opens the others)
#include "output.h"
#undef private

using namespace gipsy;

namespace {

bool finite_block(const double *a, int n) {
  for (int k = 0; k < n; k++)
    if (!std::isfinite(a[k])) return false;
  return true;
}

bool inside(const double *x, int n, const double *box) {
  for (int p = 0; p < n; p++)
    for (int k = 0; k < 3; k++) {
      const double c = x[3 * p + k];
      if (!(c >= box[k] && c <= box[3 + k])) return false;
    }
  return true;
}

// Whether a run may skip the `run` command's per-call work (quiet_run): a run was set up before,
// and nothing writes output during a run (no dump, no restart file, thermo only at run ends).
bool may_run_quietly(const FixGipsyCoupling *fix) {
  const LAMMPS *lmp = fix->lmp;
  return lmp->update->first_update != 0 && lmp->output->ndump == 0 && lmp->output->restart_flag == 0 &&
         lmp->output->thermo_every == 0;
}

// `run n pre no post no` without what it does per call around the steps that only prints or
// times: no command parsing and echo, no timer reset with its barrier, no loop-time report; the
// thermo header and line of Output::setup go nowhere (screen and log unset around it: gipsy's
// thermo is `step atoms` with lost atoms ignored, so it computes nothing and warns of nothing).
// Output::setup itself stays: its bookkeeping of output and compute steps is part of a run (the
// DEM-only pile of tests/coupling/test_free_run.py differs in the last bits without it). The steps
// are the same: Integrate::run(n) with the run's step range set as the command sets it, then
// Integrate::cleanup (the fixes' post_run). Warnings of the steps are printed as usual.
void quiet_run(FixGipsyCoupling *fix, int n) {
  Update *update = fix->lmp->update;
  update->whichflag = 1;
  update->nsteps = n;
  update->firststep = update->ntimestep;
  update->laststep = update->ntimestep + n;
  update->beginstep = update->firststep;
  update->endstep = update->laststep;
  LAMMPS *lmp = fix->lmp;
  FILE *screen = lmp->screen, *log = lmp->logfile;
  lmp->screen = nullptr;  // the thermo header and line it prints
  lmp->logfile = nullptr;
  lmp->output->setup(0);
  lmp->screen = screen;
  lmp->logfile = log;
  lmp->output->next_thermo = lmp->output->next = update->laststep + 1;  // no thermo line at the end
  update->integrate->run(n);
  update->integrate->cleanup();
  update->whichflag = 0;
  update->firststep = update->laststep = 0;
  update->beginstep = update->endstep = 0;
}

int count_of(const FixGipsyCoupling *fix, const Bound &b) {
  return b.kind == 0 ? fix->beams[b.index].count : fix->shells[b.index].nnodes;
}

}  // namespace

extern "C" {

// 1 if a quiet advance (gh_coupled_advance with quiet != 0) would run quietly now, else 0.
int gh_may_run_quietly(void *fixp) { return may_run_quietly(as_fix(fixp)) ? 1 : 0; }

// Forget every binding (the caller's arrays are no longer to be used).
void gh_bind_clear(void *fixp) { as_fix(fixp)->bound.clear(); }

// Bind beam (kind 0) or shell (kind 1) `index` to the caller's arrays, count*3 doubles each,
// which must outlive the binding: targets x, v, w (w: beams; may be null) and the loads written
// back, force and moment (moment: beams; may be null). Returns the binding's slot.
int gh_bind(void *fixp, int kind, int index, const double *x, const double *v, const double *w,
            double *force, double *moment) {
  FixGipsyCoupling *fix = as_fix(fixp);
  Bound b;
  b.kind = kind;
  b.index = index;
  b.x = x;
  b.v = v;
  b.w = kind == 0 ? w : nullptr;
  b.force = force;
  b.moment = kind == 0 ? moment : nullptr;
  fix->bound.push_back(b);
  return int(fix->bound.size()) - 1;
}

// A coupled advance of nsteps DEM steps (collective). Slots with write[slot] != 0 first take
// their bound targets (checked: finite, positions in box = lo[3], hi[3]; on the first bad slot
// nothing is changed, *bad is set to it and -1 returned). Then the advance runs, and every bound
// slot's mean loads over it (the trapezoidal sums, or with end_of_step the end-of-step sums,
// divided by the step count) go into its force / moment arrays and its work [J] into works[slot].
// Returns the step count of the sums. quiet != 0: the steps run as quiet_run does when
// may_run_quietly allows it (nothing printed), else as the `run` command (a thermo header and
// lines and the loop time to the screen and the log).
int gh_coupled_advance(void *fixp, int nsteps, int interpolate, int end_of_step, const int *write,
                       const double *box, int *bad, double *works, int quiet) {
  FixGipsyCoupling *fix = as_fix(fixp);
  const double t0 = FixGipsyCoupling::now();
  const int nb = int(fix->bound.size());
  for (int s = 0; s < nb; s++) {
    if (!write[s]) continue;
    const Bound &b = fix->bound[s];
    const int n = 3 * count_of(fix, b);
    if (!finite_block(b.x, n) || !inside(b.x, n / 3, box) || !finite_block(b.v, n) ||
        (b.w && !finite_block(b.w, n))) {
      *bad = s;
      return -1;
    }
  }
  for (int s = 0; s < nb; s++) {
    if (!write[s]) continue;
    const Bound &b = fix->bound[s];
    if (b.kind == 0) {
      Beam &m = fix->beams[b.index];
      const int n = 3 * m.count;
      m.x_new.assign(b.x, b.x + n);
      m.v.assign(b.v, b.v + n);
      if (b.w) m.omega.assign(b.w, b.w + n);
    } else {
      Shell &m = fix->shells[b.index];
      const int n = 3 * m.nnodes;
      m.x_new.assign(b.x, b.x + n);
      m.v.assign(b.v, b.v + n);
      m.moving = true;
      m.applied = -1.0;
    }
  }
  // gh_fix_begin
  fix->nsteps = nsteps;
  fix->step = 0;
  fix->nacc = 0;
  fix->interpolate = interpolate != 0;
  for (Beam &m : fix->beams) {
    std::fill(m.force.begin(), m.force.end(), 0.0);
    std::fill(m.torque.begin(), m.torque.end(), 0.0);
    std::fill(m.force_end.begin(), m.force_end.end(), 0.0);
    std::fill(m.torque_end.begin(), m.torque_end.end(), 0.0);
    m.work = 0.0;
  }
  for (Shell &m : fix->shells) {
    std::fill(m.force.begin(), m.force.end(), 0.0);
    std::fill(m.force_end.begin(), m.force_end.end(), 0.0);
    m.work = 0.0;
  }
  const double t1 = FixGipsyCoupling::now();
  if (quiet && may_run_quietly(fix)) {
    quiet_run(fix, nsteps);
  } else {
    char cmd[64];
    std::snprintf(cmd, sizeof(cmd), "run %d pre no post no", nsteps);
    fix->lmp->input->one(cmd);
  }
  // gh_fix_end
  for (Beam &m : fix->beams) m.x_old = m.x_new;
  for (Shell &m : fix->shells) {
    m.x_old = m.x_new;
    m.moving = false;
  }
  const double t2 = FixGipsyCoupling::now();
  const double k = double(std::max(fix->nacc, 1));
  for (int s = 0; s < nb; s++) {
    const Bound &b = fix->bound[s];
    if (b.kind == 0) {
      Beam &m = fix->beams[b.index];
      const int n = 3 * m.count;
      const std::vector<double> &f = end_of_step ? m.force_end : m.force;
      const std::vector<double> &t = end_of_step ? m.torque_end : m.torque;
      MPI_Allreduce(f.data(), b.force, n, MPI_DOUBLE, MPI_SUM, fix->world);
      for (int q = 0; q < n; q++) b.force[q] /= k;
      if (b.moment) {
        MPI_Allreduce(t.data(), b.moment, n, MPI_DOUBLE, MPI_SUM, fix->world);
        for (int q = 0; q < n; q++) b.moment[q] /= k;
      }
      MPI_Allreduce(&m.work, &works[s], 1, MPI_DOUBLE, MPI_SUM, fix->world);
    } else {
      Shell &m = fix->shells[b.index];
      const int n = 3 * m.nnodes;
      const std::vector<double> &f = end_of_step ? m.force_end : m.force;
      MPI_Allreduce(f.data(), b.force, n, MPI_DOUBLE, MPI_SUM, fix->world);
      for (int q = 0; q < n; q++) b.force[q] /= k;
      MPI_Allreduce(&m.work, &works[s], 1, MPI_DOUBLE, MPI_SUM, fix->world);
    }
  }
  const double t3 = FixGipsyCoupling::now();
  fix->step_timers[0] += t1 - t0;
  fix->step_timers[1] += t2 - t1;
  fix->step_timers[2] += t3 - t2;
  return fix->nacc;
}

// Seconds of the coupled advances so far, by part: [surface update, LIGGGHTS' steps, load read]
// (this rank).
void gh_coupled_timers(void *fixp, double *out) {
  FixGipsyCoupling *fix = as_fix(fixp);
  for (int k = 0; k < 3; k++) out[k] = fix->step_timers[k];
}

}  // extern "C"
