# SPDX-License-Identifier: GPL-3.0-or-later
"""Where a structure is solved under MPI: distributed over the ranks, or whole on every rank.

``structures[i].partition`` chooses:

- ``distributed``: dolfinx partitions the mesh over the ranks (``MPI.COMM_WORLD``); assembly,
  factorization and every Newton norm exchange messages between them, several per iteration.
- ``replicated``: every rank builds and solves the whole structure on ``MPI.COMM_SELF``. The
  inputs are the same on every rank (the DEM's contact loads are summed over the ranks by the
  LIGGGHTS helper before the structure sees them), and so is the arithmetic, so every rank holds
  the same state, and that state is the serial run's bit for bit. The structure then costs its
  serial time on every rank and sends no message.
- ``auto`` (the default): replicated when the structure has at most :data:`AUTO_POINTS` coupling
  points, else distributed.

Why: a small structure has too little work per step to pay for the messages. Case 6.1 (a 10-element
rod, 250 steps, ``mpirun -n 2`` on a shared 2-core machine at load 14) spent 23.3 s in the
distributed rod against 1.56 s replicated, and the whole run took 49.5 s against 20.7 s; the
replicated results.h5 equals the serial one in every dataset (``tools/compare_results``). On a
crowded machine each message can wait for the peer rank to be scheduled again, so messages, not
arithmetic, set the cost; a replicated structure degrades to the serial cost instead.
"""

from __future__ import annotations

from typing import Any

__all__ = ["AUTO_POINTS", "structure_comm"]

#: ``partition: auto`` replicates a structure with at most this many coupling points (beam contact
#: spheres, shell or membrane nodes). A serial factorization of a structure this size takes a few
#: milliseconds; beyond it the ranks' share of the work can pay for their messages.
AUTO_POINTS = 2000


def structure_comm(partition: str, points: int, comm: Any) -> Any:
    """The communicator to build a structure on: ``comm`` itself, or ``MPI.COMM_SELF`` (replicated).

    ``partition``: the scene's ``auto`` / ``replicated`` / ``distributed``; ``points``: the
    structure's number of coupling points. A serial run (no ``comm`` or one rank) keeps ``comm``.
    """
    if comm is None or comm.size == 1 or partition == "distributed":
        return comm
    if partition == "replicated" or points <= AUTO_POINTS:
        from mpi4py import MPI

        return MPI.COMM_SELF
    return comm
