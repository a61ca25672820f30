# SPDX-License-Identifier: GPL-3.0-or-later
"""Several compiled scalar forms summed over the ranks with one reduction.

:func:`dolfinx.fem.assemble_scalar` packs the form's constants and coefficients and assembles;
the caller then sums each value over the ranks. :class:`ScalarForms` does the same per form with
dolfinx's own C++ calls (``pack_constants``, ``pack_coefficients``, ``assemble_scalar``: the same
values, bit for bit), keeps an empty constants array once, and sums all the values in one
``allreduce`` of a numpy array (elementwise, in the order a reduction of each float has: the same
sums), none on one rank. Case 6.1's two beam energies: ~60 -> ~30 us a frame.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from mpi4py import MPI

__all__ = ["ScalarForms"]


class ScalarForms:
    """``self()``: the global values (floats) of compiled scalar forms, in their order (collective)."""

    def __init__(self, forms: list[Any] | tuple[Any, ...], comm: Any) -> None:
        from dolfinx import cpp

        self._fem = cpp.fem
        self._forms = [f._cpp_object for f in forms]
        self.comm = comm
        # a form without constants packs an empty array: kept (one packed each call otherwise)
        packed = [self._fem.pack_constants(f) for f in self._forms]
        self._constants = [c if c.size == 0 else None for c in packed]

    def __call__(self) -> tuple[float, ...]:
        """The values summed over the ranks (one reduction for all of them; none on one rank)."""
        fem = self._fem
        local = [
            fem.assemble_scalar(f, fem.pack_constants(f) if c is None else c, fem.pack_coefficients(f))
            for f, c in zip(self._forms, self._constants, strict=True)
        ]
        if self.comm.size == 1:
            return tuple(float(v) for v in local)
        total = self.comm.allreduce(np.array(local, dtype=np.float64), op=MPI.SUM)
        return tuple(float(v) for v in total)
