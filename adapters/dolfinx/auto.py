# SPDX-License-Identifier: GPL-3.0-or-later
"""The switch of ``model: auto``, shared by the beam (:mod:`.beam_auto`) and the shell (:mod:`.shell_auto`).

A structure with ``model: auto`` runs its linear model while the largest nodal rotation stays at or
below ``switch_rotation`` [rad]; at the start of the first step whose initial state passes it, it
builds the nonlinear model (once) and carries the state over. :class:`AutoSwitch` holds what the
beam and the shell do alike:

- the check against ``switch_rotation`` and the switch itself: the structure carries its state
  over (:func:`carry_history` for the integrator's part), then the first switch is kept
  in ``switch_time`` [s], ``switch_step`` and ``switch_indicator`` [rad] (``gipsy run`` writes the
  time to ``results.h5`` as ``model_switch_time``) and said once on stderr (rank 0; ``report``
  False keeps it quiet);
- snapshots tagged with the model they belong to (:meth:`AutoSwitch.save_state`,
  :meth:`AutoSwitch.restore_state`); restoring a linear snapshot after the switch goes back to the
  linear model, and the next step switches again at the same state without building anything; such
  a snapshot has no partition-free form (:meth:`AutoSwitch.global_state`).

:func:`max_rotation` is the indicator over rows of rotation vectors. What differs (the models, how
a rotation is stored, which nodes count) stays with the structures.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
from mpi4py import MPI

__all__ = ["AutoSwitch", "max_rotation", "carry_history"]


def max_rotation(rotations: np.ndarray, comm: MPI.Comm) -> float:
    """``max |theta|`` [rad] over rows ``rotations`` (n, 3) of rotation vectors on all ranks (collective)."""
    local = float(np.max(np.linalg.norm(rotations, axis=1), initial=0.0))
    return float(comm.allreduce(local, op=MPI.MAX))


def carry_history(li: Any, ni: Any, w_n: np.ndarray) -> None:
    """Set the integrator ``ni`` to the history of ``li``, with ``w_n`` as its last converged unknown.

    The time step, velocity and acceleration (dynamic schemes), time and step counter and the
    energy books are copied; a quasi-static predictor's last increment is dropped.
    """
    if ni.dt != li.dt:
        ni.set_dt(li.dt)
    ni.w_n.x.array[:] = w_n
    for name in ("v_n", "a_n"):
        if hasattr(li, name) and hasattr(ni, name):
            getattr(ni, name).x.array[:] = getattr(li, name).x.array
    if hasattr(ni, "_dw"):
        ni._dw = None
    ni.t, ni.step_index = li.t, li.step_index
    if li.books is not None and ni.books is not None:  # the energy books go on
        ni.books.restore(li.books.save())


class AutoSwitch:
    """The shared part of a ``model: auto`` structure (see the module docstring); a mixin.

    It comes before the structure's class in the bases (``class AutoBeamStructure(AutoSwitch,
    BeamStructure)``): its :meth:`save_state` and :meth:`restore_state` wrap the structure's. The
    structure provides ``kind``, ``name``, ``comm``, ``auto_spec`` (its spec, with ``model: auto``
    and ``switch_rotation``), ``switched`` (whether the nonlinear model is the one running),
    ``rotation_indicator()`` (the linear model's ``max |rotation|``, collective), ``_to_nonlinear()``
    (carry the state over and run the nonlinear model; returns the linear integrator, whose time and
    step are the switch's) and ``_run_model(nonlinear, snapshot)`` (make the model a snapshot
    belongs to the running one, before the structure restores the snapshot).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        #: time [s], step and ``max |rotation|`` [rad] of the switch to the nonlinear model
        #: (None: not switched)
        self.switch_time: float | None = None
        self.switch_step: int | None = None
        self.switch_indicator: float | None = None
        #: say the switch on stderr (rank 0)
        self.report = True

    def _switch_if_rotated(self) -> None:
        """Switch to the nonlinear model if the rotations passed ``switch_rotation`` (collective)."""
        ind = self.rotation_indicator()
        if ind > self.auto_spec.switch_rotation:
            self._switch(ind)

    def _switch(self, indicator: float) -> None:
        """Carry the state over to the nonlinear model; keep and say the first switch."""
        li = self._to_nonlinear()
        if self.switch_time is None:
            self.switch_time, self.switch_step = float(li.t), int(li.step_index)
            self.switch_indicator = indicator
            # once per job: a replicated structure (gipsy_cosim.partition) is on COMM_SELF on every rank
            if self.report and MPI.COMM_WORLD.rank == 0:
                sys.stderr.write(
                    f"\ngipsy: {self.kind} {self.name!r}: model auto switched from linear to nonlinear at "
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
        self._run_model(state["auto_model"] == "nonlinear", state["state"])
        super().restore_state(state["state"])
        self.switch_time, self.switch_step, self.switch_indicator = state["switch"]

    def global_state(self, state: Any) -> Any | None:
        """None: a snapshot tagged with its model has no partition-free form (same rank count only)."""
        return None
