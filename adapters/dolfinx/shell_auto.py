# SPDX-License-Identifier: GPL-3.0-or-later
"""The ``auto`` shell model: linear until the rotations grow, then the large-rotation shell.

:class:`AutoShellStructure` is a :class:`~.shell.ShellStructure` that runs the linear shell (one
factorization, one back-substitution per step) while the largest nodal rotation ``max |theta|``
stays at or below ``spec.switch_rotation`` [rad] (default 0.1: the neglected terms are of
relative size ~``theta``/2 in the strains and ``theta^2`` in the kinematics). At the start of the
first step whose initial state passes it, the nonlinear model is built (forms and solver, once)
on the SAME dolfinx mesh and space, and the state is carried over by copying the arrays: the
shell's unknown is the total displacement and total rotation vector in both models (no stored
rotation to convert, unlike the beam's ``Q_n``), so displacement, velocity, acceleration, time,
step counter and the written contact loads carry over exactly.

The switch is said once on stderr (rank 0) and kept in :attr:`AutoShellStructure.switch_time`
(``results.h5``: ``model_switch_time``). Snapshots name their model, as for the beam
(:mod:`.beam_auto`).
"""

from __future__ import annotations

import dataclasses
import sys
from typing import Any

import numpy as np
from mpi4py import MPI

from gipsy_cosim.errors import ConfigError
from gipsy_dolfinx.shell import ShellModel, ShellStructure
from gipsy_dolfinx.shell_spec import ShellSpec

__all__ = ["AutoShellStructure"]


class AutoShellStructure(ShellStructure):
    """A shell with ``model: auto`` (see the module docstring)."""

    def __init__(self, spec: ShellSpec, comm=MPI.COMM_WORLD, surface=None) -> None:
        if not isinstance(spec, ShellSpec) or spec.model != "auto":
            raise ConfigError(f"given {getattr(spec, 'model', spec)!r}, expected a ShellSpec with model auto")
        super().__init__(dataclasses.replace(spec, model="linear"), comm, surface=surface)
        self.auto_spec = spec
        self._nl_spec = dataclasses.replace(spec, model="nonlinear")
        self._lin: tuple[Any, Any] | None = None  # (model, integrator) of the linear phase
        self._nl: tuple[Any, Any] | None = None
        self.switch_time: float | None = None
        self.switch_step: int | None = None
        self.switch_indicator: float | None = None
        self.report = True

    @property
    def switched(self) -> bool:
        """Whether the nonlinear model is the one running."""
        return self._nl is not None and self.model is self._nl[0]

    def rotation_indicator(self) -> float:
        """``max |theta|`` [rad] over the owned nodes of all ranks (collective)."""
        m = self._ensure()
        theta = m.w.x.array[m.nodes.owned_dofs[:, 3:]]
        local = float(np.max(np.linalg.norm(theta, axis=1), initial=0.0))
        return float(self.comm.allreduce(local, op=MPI.MAX))

    def advance(self, dt: float) -> None:
        """One step; first switch to the nonlinear model if the rotations passed the threshold."""
        if not self.switched and self.integrator is not None:
            ind = self.rotation_indicator()
            if ind > self.auto_spec.switch_rotation:
                self._switch(ind)
        super().advance(dt)
        if self._lin is None:
            self._lin = (self.model, self.integrator)

    def _nonlinear(self) -> tuple[Any, Any]:
        """The nonlinear model and integrator, built at the first call only."""
        if self._nl is None:
            if self._lin is None:  # a restore before the first step: the linear model, no integrator
                self._lin = (self._ensure(), None)
            lin_model, lin_int = self._lin
            model = ShellModel(self._nl_spec, self.comm, mesh_of=lin_model)
            model.w.x.array[:] = lin_model.w.x.array
            self.spec, self.model = self._nl_spec, model
            self._nl = (model, self._make_integrator(1.0 if lin_int is None else lin_int.dt))
        return self._nl

    def _use(self, which: tuple[Any, Any], spec: ShellSpec) -> None:
        self.model, self.integrator = which
        self.spec = spec

    def _switch(self, indicator: float) -> None:
        lin_model, li = self._lin
        nl_model, ni = self._nonlinear()
        nl_model.w.x.array[:] = lin_model.w.x.array
        ni.w_n.x.array[:] = li.w_n.x.array
        for name in ("v_n", "a_n"):
            if hasattr(li, name) and hasattr(ni, name):
                getattr(ni, name).x.array[:] = getattr(li, name).x.array
        if hasattr(ni, "_dw"):
            ni._dw = None
        if ni.dt != li.dt:
            ni.set_dt(li.dt)
        ni.t, ni.step_index = li.t, li.step_index
        nl_model.contact[:] = lin_model.contact
        nl_model.set_time(li.t, li.t)
        self._use(self._nl, self._nl_spec)
        if self.switch_time is None:
            self.switch_time, self.switch_step = float(li.t), int(li.step_index)
            self.switch_indicator = indicator
            if self.report and self.comm.rank == 0:
                sys.stderr.write(
                    f"\ngipsy: shell {self.name!r}: model auto switched from linear to nonlinear at "
                    f"t = {self.switch_time:.6g} s (step {self.switch_step}): max rotation "
                    f"{indicator:.3g} rad > switch_rotation {self.auto_spec.switch_rotation:g} rad\n"
                )
                sys.stderr.flush()

    def save_state(self) -> Any:
        """The running model's snapshot, tagged with that model."""
        return {
            "auto_model": "nonlinear" if self.switched else "linear",
            "state": super().save_state(),
            "switch": (self.switch_time, self.switch_step, self.switch_indicator),
        }

    def restore_state(self, state: Any) -> None:
        """Return to :meth:`save_state` (in the model the snapshot belongs to)."""
        if state["auto_model"] == "nonlinear":
            self._use(self._nonlinear(), self._nl_spec)
        else:
            if self._lin is None or self._lin[1] is None:  # a fresh shell (restart): its integrator
                snap = state["state"]["integrator"]
                if snap is not None:
                    self.integrator = self._make_integrator(snap.get("dt", 1.0))
                    self._lin = (self._ensure(), self.integrator)
            if self._lin is not None:
                self._use(self._lin, dataclasses.replace(self.auto_spec, model="linear"))
        super().restore_state(state["state"])
        self.switch_time, self.switch_step, self.switch_indicator = state["switch"]

    def global_state(self, state: Any) -> Any | None:
        """None: a snapshot tagged with its model has no partition-free form (same rank count only)."""
        return None

    def finalize(self) -> None:
        """Free both models' solvers (collective)."""
        for pair in (self._lin, self._nl):
            if pair is not None and pair[1] is not None:
                pair[1].solver.destroy()
        self._lin = self._nl = None
        self.integrator = None
