# SPDX-License-Identifier: GPL-3.0-or-later
"""Predictors of the first Newton iterate of a dynamic step (Newmark and generalized-alpha).

Newton starts a dynamic step from ``w = w_n + dw_pred``; the converged answer does not depend on
it, only the iterations do. Both predictors below are consistent with the Newmark update that
the integrators use (the same relations in generalized-alpha): putting ``dw_pred`` into
``a = c0 dw - c1 v_n - c2 a_n`` and ``v = v_n + dt ((1 - gamma) a_n + gamma a)`` gives

``constant_acceleration``
    ``dw = dt v_n + dt^2 / 2 a_n``: the predicted acceleration is ``a_n`` and the velocity
    ``v_n + dt a_n`` (the motion's Taylor series to second order). Error ``dt^3 / 6`` times the
    jerk: for a mode of frequency f at ``2 pi f dt = 0.13`` (200 Hz, dt 1e-4 s) about 2e-3 of
    the step's increment.
``explicit_newmark``
    ``dw = dt v_n + dt^2 (1/2 - beta) a_n``: the predicted acceleration is zero (the classical
    explicit Newmark predictor). Error of order ``beta dt^2 a``: ``beta`` times the step's
    acceleration part; worse for a structure carrying a load (its acceleration is not zero).
``none``
    ``dw = 0``: start at the last converged state.

Measured on the shell (``benchmarks/bench_shell_newton.py``, ``tests/shell/test_shell_predictor.py``):
a shell has modes far above ``1 / dt`` (shear, membrane, drilling), which average-acceleration
Newmark carries undamped, so ``a_n`` holds their step-to-step alternation, and extrapolating it
by ``dt^2 / 2`` multiplies their amplitude by ``(omega dt)^2 / 2``. On case 6.2's chute under the
grains the predictors save 4-10 % of the iterations (3.14 or 3.33 to 3.00 per step); on a plate released
from a mode shape (its initial acceleration full of such modes) every predicted step diverged.
So the shell does not predict by default. A predicted step whose solve fails is solved again
from ``w_n`` (counted in the integrator's ``predictor_failures``).

For a model whose unknown holds a per-step increment (the nonlinear shell's and the beam's
incremental rotation vector, zero at the start of the step, with spatial rates), the same
formula predicts the step's rotation increment from the angular rates. The values at Dirichlet
dofs do not matter: the first Newton increment sets them to their prescribed values.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from gipsy_cosim.errors import ConfigError

__all__ = ["Predictor", "PREDICTORS", "check_predictor", "predicted_increment"]

Predictor = Literal["none", "constant_acceleration", "explicit_newmark"]
PREDICTORS: tuple[str, ...] = ("none", "constant_acceleration", "explicit_newmark")


def check_predictor(kind: str) -> Predictor:
    """``kind`` if it names a predictor, else a ConfigError naming the choices."""
    if kind not in PREDICTORS:
        raise ConfigError(f"given predictor {kind!r}, expected one of {', '.join(PREDICTORS)}")
    return kind  # type: ignore[return-value]


def predicted_increment(kind: Predictor, v_n: np.ndarray, a_n: np.ndarray, dt: float, beta: float,
                        out: np.ndarray) -> bool:
    """Write the predicted step increment ``dw`` into ``out``; False (``out`` untouched) for none."""
    if kind == "none":
        return False
    c = 0.5 if kind == "constant_acceleration" else 0.5 - beta
    np.multiply(v_n, dt, out=out)
    out += (c * dt * dt) * a_n
    return True
