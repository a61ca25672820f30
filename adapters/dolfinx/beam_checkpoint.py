# SPDX-License-Identifier: GPL-3.0-or-later
"""A beam's saved state in a partition-independent form, for restarts on another rank count.

:meth:`BeamStructure.save_state` holds each rank's local arrays (its dofs, with ghosts, in its
own order). :func:`to_global` keys every value by the mesh's original cell index and the value's
place in that cell (``original cell * dofs per cell + local dof``), which does not depend on the
partition, and gathers them on every rank; :func:`from_global` fills a beam built on any number of
ranks from that form. Arrays on the displacement/rotation space (unknowns, velocity,
acceleration, increments, nodal rotation matrices) and on the quadrature spaces (rotations and
curvatures at the quadrature points) are mapped; scalars and the global contact loads are copied.
The matrix of a modified-Newton factorization (``factorization``, this rank's rows) is not kept:
on another partition the restarted run makes a new Jacobian at its first step.
The same functions map any integrator snapshot of :mod:`.integrators` whose model keeps no state
of its own (``"model": None``: the shell, see :mod:`.shell_checkpoint`), and :func:`gather_dofs` /
:func:`scatter_dofs` map any array on a dolfinx space.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["to_global", "from_global", "gather_dofs", "scatter_dofs"]

# integrator arrays on the structure's space V (arc_prev: the arc-length step's last increment)
_ON_V = ("w", "w_n", "v", "a", "dw", "arc_prev", "support_reactions")
_ON_Q = ("Qn", "kn", "Qm")  # model arrays on the quadrature spaces


def _layout(space: Any) -> tuple[np.ndarray, np.ndarray, int]:
    """(local block dofs per local cell (c, d), partition-free keys (c, d), block size)."""
    msh = space.mesh
    tdim = msh.topology.dim
    imap = msh.topology.index_map(tdim)
    n = imap.size_local + imap.num_ghosts
    cells = np.asarray(space.dofmap.list)[:n]
    orig = np.asarray(msh.topology.original_cell_index, dtype=np.int64)[:n]
    per = cells.shape[1]
    keys = orig[:, None] * per + np.arange(per)[None, :]
    return cells, keys, int(space.dofmap.index_map_bs)


def gather_dofs(space: Any, values: np.ndarray, comm: Any, width: int | None = None) -> dict[str, np.ndarray]:
    """Key and gather the block values ``values`` (local blocks x width) of a space's dofs (collective)."""
    cells, keys, bs = _layout(space)
    width = bs if width is None else width
    blocks = np.asarray(values).reshape(-1, width)
    k = keys.ravel()
    v = blocks[cells.ravel()]
    allk = np.concatenate(comm.allgather(k))
    allv = np.concatenate(comm.allgather(v))
    uniq, first = np.unique(allk, return_index=True)
    return {"keys": uniq, "values": allv[first]}


def scatter_dofs(
    space: Any, g: dict[str, np.ndarray], shape: tuple[int, ...], width: int | None = None
) -> np.ndarray:
    """The local array (``shape``, ghosts included) of a space from :func:`gather_dofs`'s form."""
    cells, keys, bs = _layout(space)
    width = bs if width is None else width
    out = np.zeros((int(np.prod(shape)) // width, width))
    idx = np.searchsorted(g["keys"], keys.ravel())
    out[cells.ravel()] = g["values"][idx]
    return out.reshape(shape)


def _map_state(state: dict[str, Any], on_v: Any, on_q: Any, on_nodes: Any) -> dict[str, Any]:
    """A copy of an integrator snapshot (or of its global form) with its arrays mapped.

    ``on_v(value)`` maps an array on the beam's space, ``on_q(name, value)`` one on a quadrature
    space of the model, ``on_nodes(value)`` the nodal rotation matrices; the model's kept
    factorization is dropped (None); scalars and the global contact loads are kept as they are.
    """
    out: dict[str, Any] = {}
    for key, val in state.items():
        if key in _ON_V and val is not None:
            out[key] = on_v(val)
        elif key == "model" and val is not None:
            m = {}
            for mk, mv in val.items():
                if mk in _ON_Q:
                    m[mk] = on_q(mk, mv)
                elif mk == "Q_nodes":
                    m[mk] = on_nodes(mv)
                elif mk == "factorization":
                    m[mk] = None  # this rank's matrix rows: meaningless on another partition
                else:
                    m[mk] = mv
            out[key] = m
        else:
            out[key] = val
    return out


def to_global(model: Any, state: dict[str, Any], comm: Any) -> dict[str, Any]:
    """The partition-free form of a beam (or stateless-model) integrator's ``save_state`` (collective)."""
    return _map_state(
        state,
        lambda v: gather_dofs(model.V, v, comm),
        lambda name, v: gather_dofs(getattr(model, name).function_space, v, comm),
        lambda v: gather_dofs(model.V, v, comm, width=9),
    )


def from_global(model: Any, g: dict[str, Any]) -> dict[str, Any]:
    """An integrator state for this partition from :func:`to_global`'s form."""
    nv = model.w.x.array.shape

    def on_q(name: str, v: Any) -> np.ndarray:
        f = getattr(model, name)
        return scatter_dofs(f.function_space, v, f.x.array.shape)

    return _map_state(
        g,
        lambda v: scatter_dofs(model.V, v, nv),
        on_q,
        lambda v: scatter_dofs(model.V, v, (nv[0] // 6, 3, 3), width=9),
    )
