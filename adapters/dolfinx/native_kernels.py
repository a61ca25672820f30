# SPDX-License-Identifier: GPL-3.0-or-later
"""Compiler flags for the residual kernel that every Newton iteration assembles.

dolfinx compiles a form's C kernel with ``-O2`` for any processor of the architecture, without
its newer vector instructions. Compiled for the machine it runs on (``-O3 -march=native``), the
nonlinear shell's residual kernel (the exponential map of the rotation, the strains and their
variations at nine quadrature points per cell) assembles case 6.2's residual in 0.74-0.77 of the
CPU time (``-O2 -march=native``: 0.92), with the same vector to the bit on the project's machine
(``benchmarks/bench_shell_newton.py``, option ``step-O2``; ``tests/shell/test_native_kernels.py``
compares them to round-off).

Only the residual gets these flags: it is assembled at every iteration, whereas the Jacobian of
modified Newton is assembled a few times per run and its form is the slow one to compile (minutes
for the shell); it keeps dolfinx's default flags and cache.

The kernels land in dolfinx's form cache keyed by the flags, not by the processor: a cache shared
between machines of different processors (a home directory on a cluster's file system) may hand
a node a kernel made for another one's instructions (an illegal-instruction crash). There, set
``GIPSY_NATIVE_KERNELS=0`` in the environment: the residual is then compiled with dolfinx's
default flags.
"""

from __future__ import annotations

import os

__all__ = ["NATIVE_FLAGS", "residual_jit_options"]

#: what the residual kernel is compiled with (``-g0``: no debug information, as dolfinx's default)
NATIVE_FLAGS = ["-O3", "-march=native", "-g0"]


def residual_jit_options(jit_options: dict | None = None) -> dict | None:
    """``jit_options`` for the residual: the given ones with :data:`NATIVE_FLAGS` as compile flags.

    Unchanged (the given options, possibly None) when ``GIPSY_NATIVE_KERNELS`` is ``0``, or when
    the caller set its own ``cffi_extra_compile_args``.
    """
    if os.environ.get("GIPSY_NATIVE_KERNELS", "1").strip() == "0":
        return jit_options
    if jit_options is not None and "cffi_extra_compile_args" in jit_options:
        return jit_options
    return {**(jit_options or {}), "cffi_extra_compile_args": list(NATIVE_FLAGS)}
