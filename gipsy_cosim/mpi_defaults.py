# SPDX-License-Identifier: GPL-3.0-or-later
"""MPI and OpenMP settings that let several ranks degrade gracefully on a shared machine.

Open MPI's ranks **busy-poll** while they wait in a collective or a receive: a rank that has
finished its share of a step polls until the peer's message arrives. On a machine with as many
free cores as ranks that is the fastest wait. On a shared machine (other jobs, or more ranks than
cores) every one of a step's many exchanges waits for the peer rank to be scheduled, and polling
processes are scheduled badly there (the ranks got 1-30 % of a core each, less than a fair share).
Open MPI only yields on its own when mpirun knows the node is oversubscribed (more ranks than
slots), not when other people's jobs take the cores.

Measured (cases/grains_on_shell/README.md, "Scaling"): the 2 000-grain scene of
``benchmarks/bench_scaling.py`` on the paper's 6161-node chute, 2 ranks on the 2 shared cores at
load average 5-6: 1224 ms per coupling step busy-polling against 178 ms with
``mpi_yield_when_idle`` (serial: 222-282 ms in the same minutes); ``benchmarks/bench_ranks.py``
for cases 6.1 and 6.2 (x12.5 -> x2.1 and x5.2 -> x2.3 against serial at load 7-12). With no
other runnable process a ``sched_yield`` returns at once, so on free cores the setting should
cost nothing (not measured: there was no quiet machine).

:func:`apply` sets, where the user has not set them already:

- ``OMPI_MCA_mpi_yield_when_idle=1``: a waiting rank calls ``sched_yield`` in its progress loop;
- ``OMP_NUM_THREADS=1`` under an MPI launch of more than one rank: MUMPS and the BLAS behind
  PETSc would otherwise start one OpenMP thread per core in every rank (2 ranks x 2 threads on
  2 cores), and OpenMP's waiting threads spin too.

:func:`crowded` words the warning ``gipsy run`` gives when several ranks start on a machine whose
load average already fills its cores: yielding stops the waste, but every exchange still waits
until the peer rank is scheduled again, so such a run can be slower than a serial one.

It must run before MPI is initialised (``from mpi4py import MPI``) and before the OpenMP runtime
is loaded (``import dolfinx``); ``gipsy_cosim/__init__.py`` calls it first. A value the user gave
(in the environment, or ``mpirun --mca``, which wins over the environment) is kept.
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping

__all__ = ["YIELD", "apply", "crowded"]

YIELD = "OMPI_MCA_mpi_yield_when_idle"
_LAUNCHED = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE")


def _ranks(env: MutableMapping[str, str]) -> int:
    for key in _LAUNCHED:
        try:
            return int(env[key])
        except (KeyError, ValueError):
            continue
    return 1


def apply(env: MutableMapping[str, str] | None = None) -> dict[str, str]:
    """Set the defaults of the module docstring in ``env`` (default ``os.environ``); what it set."""
    env = os.environ if env is None else env
    wanted = {YIELD: "1"}
    if _ranks(env) > 1:
        wanted["OMP_NUM_THREADS"] = "1"
    done = {k: v for k, v in wanted.items() if k not in env}
    env.update(done)
    return done


def crowded(ranks: int, load: float | None = None, cores: int | None = None) -> str | None:
    """A warning when ``ranks`` > 1 start on a machine whose load fills its cores, else None."""
    if ranks <= 1:
        return None
    load = os.getloadavg()[0] if load is None else load
    cores = (os.cpu_count() or 1) if cores is None else cores
    if load < cores:
        return None
    return (
        f"{ranks} ranks start on {cores} cores with a load average of {load:.1f}: every exchange between "
        "ranks waits until the other rank is scheduled again, so this run can be slower than a serial "
        "one (measured: cases/grains_on_shell/README.md, 'Scaling'); fewer ranks may finish sooner"
    )
