# SPDX-License-Identifier: GPL-3.0-or-later
"""The ``auto`` beam model: linear until the rotations grow, then geometrically exact.

:class:`AutoBeamStructure` is a :class:`~.beam_structure.BeamStructure` that runs the linear
(Timoshenko) :class:`~.beam_model.BeamModel`, one back-substitution per step, while the largest nodal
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
  (:meth:`~.beam_model.BeamModel.accept_step`) applied from the reference state;
- the integrator's time, step counter and the written contact loads.

The switch is said once on stderr (rank 0) and kept in :attr:`AutoBeamStructure.switch_time`
(``gipsy run`` writes it to ``results.h5`` as the attribute ``model_switch_time``). A snapshot of
:meth:`save_state` names the model it belongs to; restoring a linear snapshot after the switch
goes back to the linear model (the next step switches again at the same state, without building
anything). This bookkeeping is the shell's too (:class:`~.auto.AutoSwitch`).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from mpi4py import MPI

from gipsy_cosim.errors import ConfigError
from gipsy_dolfinx.auto import AutoSwitch, carry_history, max_rotation
from gipsy_dolfinx.beam_model import BeamModel
from gipsy_dolfinx.beam_spec import BeamSpec
from gipsy_dolfinx.beam_structure import BeamStructure

__all__ = ["AutoBeamStructure"]


class AutoBeamStructure(AutoSwitch, BeamStructure):
    """A beam with ``model: auto`` (see the module docstring)."""

    def __init__(
        self,
        spec: BeamSpec,
        comm: MPI.Comm = MPI.COMM_WORLD,
        dt: float | None = None,
        interface_loads: str = "end",
    ) -> None:
        if not isinstance(spec, BeamSpec) or spec.model != "auto":
            raise ConfigError(f"given {getattr(spec, 'model', spec)!r}, expected a BeamSpec with model auto")
        super().__init__(spec, comm, dt, interface_loads)  # type: ignore[arg-type]
        self.auto_spec = spec  # the spec stays the auto one: its BeamModel is the linear model
        self.linear: BeamModel | None = None
        self.nonlinear: BeamModel | None = None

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
        return max_rotation(self.linear.w.x.array.reshape(-1, 6)[:, 3:], self.comm)

    def advance(self, dt: float) -> None:
        """One step; first switch to the nonlinear model if the rotations passed the threshold."""
        m = self._ensure()
        if not self.switched:
            m.set_dt(dt)
            m.initialize()
            self._switch_if_rotated()
        self.model.set_dt(dt)
        self._take_loads(self.model)
        self.model.step()

    def advance_bound(self, dt: float) -> float:
        """:meth:`advance` through the bound arrays: the same switch test first, then the bound step.

        Without it a coupled run (which binds every structure that can) never switched.
        """
        m = self._ensure()
        if not self.switched:
            m.set_dt(dt)
            m.initialize()
            self._switch_if_rotated()
        return super().advance_bound(dt)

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

    def _to_nonlinear(self) -> Any:
        """Carry the linear model's state over to the nonlinear one and run that; the linear integrator."""
        lin = self.linear
        nl = self._nonlinear_model()
        _carry_over(lin, nl)
        self.model = nl
        return lin.integrator

    def _run_model(self, nonlinear: bool, snapshot: Any) -> None:
        """Run the model a snapshot belongs to (the nonlinear one built at the first call)."""
        self._ensure()
        self.model = self._nonlinear_model() if nonlinear else self.linear

    def finalize(self) -> None:
        """Free both models' solvers (collective)."""
        for m in (self.linear, self.nonlinear):
            if m is not None:
                m.finalize()


def _carry_over(lin: BeamModel, nl: BeamModel) -> None:
    """Set ``nl`` to the state of ``lin`` (see the module docstring); no forms are built."""
    li, ni = lin.integrator, nl.integrator
    nl.w.x.array[:] = lin.w.x.array  # u and the total small rotation psi
    for f in (nl.Qn, nl.Qm):
        f.x.array.reshape(-1, 9)[:] = np.eye(3).ravel()
    nl.kn.x.array[:] = 0.0
    nl.Q_nodes = np.tile(np.eye(3), (nl.w.x.array.size // 6, 1, 1))
    nl.t_target = float(li.t)
    nl.accept_step()  # Q_n = exp(psi) Q_n, kappa_n, Q_nodes; psi <- 0
    carry_history(li, ni, nl.w.x.array)
    nl.contact.force[:] = lin.contact.force
    nl.contact.moment[:] = lin.contact.moment
    nl.set_time(li.t, li.t)
