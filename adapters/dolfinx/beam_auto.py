# SPDX-License-Identifier: GPL-3.0-or-later
"""The ``auto`` beam model: linear until the rotations grow, then geometrically exact.

:class:`AutoBeamStructure` is a :class:`~.beam_structure.BeamStructure` that runs the linear
(Timoshenko) :class:`~.beam.BeamModel`, one back-substitution per step, while the largest nodal
rotation ``max |psi|`` stays at or below ``spec.switch_rotation`` [rad]. The linear model's
error grows like ``psi^2`` (``1 - cos psi``, ``psi - sin psi``), so 0.1 rad (the default) keeps
it near 0.5 %. At the start of the first step whose initial state passes the threshold it builds
the nonlinear model (forms, Jacobian, solver: once, at that moment; never before, never again)
and carries the state over:

- displacement, velocity and acceleration are copied (the linear model's rotation rates are the
  spatial angular velocity and acceleration to first order in ``psi``);
- the linear model's total small rotation ``psi`` becomes the nonlinear model's stored rotation
  ``Q_n = exp(psi)`` at the quadrature points (and the nodes), its curvature
  ``kappa_n = axial(exp(psi)^T exp(psi)')`` (the exact curvature of that rotation field), and the
  rotation increment is reset to zero; this is the nonlinear model's own multiplicative update
  (:meth:`~.beam.BeamModel.accept_step`) applied from the reference state;
- the integrator's time, step counter and the written contact loads.

The switch is said once on stderr (rank 0) and kept in :attr:`AutoBeamStructure.switch_time`
(``gipsy run`` writes it to ``results.h5`` as the attribute ``model_switch_time``). A snapshot of
:meth:`save_state` names the model it belongs to; restoring a linear snapshot after the switch
goes back to the linear model (the next step switches again at the same state, without building
anything).
"""

from __future__ import annotations

import dataclasses
import sys
from typing import Any

import numpy as np
from mpi4py import MPI

from gipsy_cosim.errors import ConfigError
from gipsy_dolfinx.beam import BeamModel
from gipsy_dolfinx.beam_spec import BeamSpec
from gipsy_dolfinx.beam_structure import BeamStructure

__all__ = ["AutoBeamStructure"]


class AutoBeamStructure(BeamStructure):
    """A beam with ``model: auto`` (see the module docstring)."""

    def __init__(self, spec: BeamSpec, comm: MPI.Comm = MPI.COMM_WORLD, dt: float | None = None) -> None:
        if not isinstance(spec, BeamSpec) or spec.model != "auto":
            raise ConfigError(f"given {getattr(spec, 'model', spec)!r}, expected a BeamSpec with model auto")
        super().__init__(spec, comm, dt)
        self.linear: BeamModel | None = None
        self.nonlinear: BeamModel | None = None
        #: time [s] and step of the switch to the nonlinear model (None: not switched)
        self.switch_time: float | None = None
        self.switch_step: int | None = None
        self.switch_indicator: float | None = None
        self.report = True

    def initialize(self) -> None:
        """Build the linear model (collective, once)."""
        super().initialize()
        if self.linear is None:
            self.linear = self.model

    @property
    def switched(self) -> bool:
        """Whether the nonlinear model is the one running."""
        return self.model is not None and self.model is self.nonlinear

    def rotation_indicator(self) -> float:
        """``max |psi|`` [rad] over the linear model's nodes, all ranks (collective)."""
        assert self.linear is not None
        psi = self.linear.w.x.array.reshape(-1, 6)[:, 3:]
        local = float(np.max(np.linalg.norm(psi, axis=1), initial=0.0))
        return float(self.comm.allreduce(local, op=MPI.MAX))

    def advance(self, dt: float) -> None:
        """One step; first switch to the nonlinear model if the rotations passed the threshold."""
        m = self._ensure()
        if not self.switched:
            m.set_dt(dt)
            m.initialize()
            ind = self.rotation_indicator()
            if ind > self.spec.switch_rotation:
                self._switch(ind)
        self.model.set_dt(dt)
        self.model.step()

    def _nonlinear_model(self) -> BeamModel:
        """The nonlinear model, built (forms, solver) at the first call only."""
        if self.nonlinear is None:
            lin = self.linear
            integ = self.spec.integrator
            if integ.solver == "linear":
                integ = dataclasses.replace(integ, solver="newton")
            spec = dataclasses.replace(self.spec, model="nonlinear", integrator=integ)
            nl = BeamModel(spec, self.comm)
            has_dt = lin is not None and lin.integrator is not None
            nl.set_dt(lin.integrator.dt if has_dt else (self._dt or 1.0))
            nl.initialize()
            self.nonlinear = nl
        return self.nonlinear

    def _switch(self, indicator: float) -> None:
        lin = self.linear
        nl = self._nonlinear_model()
        _carry_over(lin, nl)
        self.model = nl
        if self.switch_time is None:
            self.switch_time = float(lin.integrator.t)
            self.switch_step = int(lin.integrator.step_index)
            self.switch_indicator = indicator
            if self.report and self.comm.rank == 0:
                sys.stderr.write(
                    f"\ngipsy: beam {self.name!r}: model auto switched from linear to nonlinear at "
                    f"t = {self.switch_time:.6g} s (step {self.switch_step}): max rotation "
                    f"{indicator:.3g} rad > switch_rotation {self.spec.switch_rotation:g} rad\n"
                )
                sys.stderr.flush()

    def save_state(self) -> Any:
        """The running model's snapshot, tagged with that model."""
        m = self._ensure()
        m.initialize()
        return {
            "auto_model": "nonlinear" if self.switched else "linear",
            "state": m.integrator.save_state(),
            "switch": (self.switch_time, self.switch_step, self.switch_indicator),
        }

    def restore_state(self, state: Any) -> None:
        """Return to :meth:`save_state` (in the model the snapshot belongs to)."""
        self._ensure()
        if state["auto_model"] == "nonlinear":
            nl = self._nonlinear_model()
            nl.integrator.restore_state(state["state"])
            self.model = nl
        else:
            self.linear.initialize()
            self.linear.integrator.restore_state(state["state"])
            self.model = self.linear
        self.switch_time, self.switch_step, self.switch_indicator = state["switch"]

    def global_state(self, state: Any) -> Any | None:
        """None: a snapshot tagged with its model has no partition-free form (same rank count only)."""
        return None

    def finalize(self) -> None:
        """Free both models' solvers (collective)."""
        for m in (self.linear, self.nonlinear):
            if m is not None:
                m.finalize()


def _carry_over(lin: BeamModel, nl: BeamModel) -> None:
    """Set ``nl`` to the state of ``lin`` (see the module docstring); no forms are built."""
    li, ni = lin.integrator, nl.integrator
    if ni.dt != li.dt:
        ni.set_dt(li.dt)
    nl.w.x.array[:] = lin.w.x.array  # u and the total small rotation psi
    for f in (nl.Qn, nl.Qm):
        f.x.array.reshape(-1, 9)[:] = np.eye(3).ravel()
    nl.kn.x.array[:] = 0.0
    nl.Q_nodes = np.tile(np.eye(3), (nl.w.x.array.size // 6, 1, 1))
    nl.t_target = float(li.t)
    nl.accept_step()  # Q_n = exp(psi) Q_n, kappa_n, Q_nodes; psi <- 0
    ni.w_n.x.array[:] = nl.w.x.array
    if hasattr(li, "v_n") and hasattr(ni, "v_n"):
        ni.v_n.x.array[:] = li.v_n.x.array
        ni.a_n.x.array[:] = li.a_n.x.array
    if hasattr(ni, "_dw"):
        ni._dw = None
    ni.t, ni.step_index = li.t, li.step_index
    nl.contact.force[:] = lin.contact.force
    nl.contact.moment[:] = lin.contact.moment
    nl.set_time(li.t, li.t)
