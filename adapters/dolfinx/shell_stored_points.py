# SPDX-License-Identifier: GPL-3.0-or-later
"""The stored rotation's part of the shell's director, evaluated once per step at the quadrature points.

The nonlinear shell's director is ``d = expm(theta) R_n(x) D`` (:mod:`.shell_forms`), with ``R_n(x)``
the stored rotation of the last converged step interpolated between the nodes
(``expm(phi(x)) R_c``, :meth:`.shell_rotations.NodalRotations.field`) and ``theta`` the step's
incremental rotation. Everything of ``R_n(x)`` is constant within a step, yet a kernel that holds
the field recomputes it, and its gradient through the exponential map's series branches, at every
quadrature point of every Newton iteration. This module evaluates, per quadrature rule of the
energy (degrees 4 and 2), the four quantities the strains need,

* ``t1_n = R_n E1``, ``t2_n = R_n E2`` (the stored frame; E1, E2 the reference tangent frame),
* ``d_n = R_n D`` (the stored director),
* ``G = grad(d_n)``, by ``grad(expm(phi) a) = -skew(expm(phi) a) T(phi) grad(phi) + expm(phi) grad(a)``
  (``T`` the tangent operator of :mod:`.rotations`, with ``skew(T(phi) dphi) = d(expm(phi))
  expm(phi)^T``), which needs no derivative of the series' branches,

into one quadrature Function of 18 components per rule, refreshed when the stored rotations
change (:meth:`StoredRotationPoints.refresh`: at each accepted step, a reset, a restore). The
energy of :func:`.shell_forms.shell_forms` then reads them (``stored_points``); the step's own
rotation uses the same identity for ``grad(expm(theta) d_n)``. The forms are the same function of
the unknown as those holding the field (the quadrature rule evaluates both at the same points);
the residual and the Jacobian are equal to rounding (``tests/shell/test_shell_stored_points.py``),
and a residual assembly costs about half (``cases/grains_on_shell/README.md``, session 9).
"""

from __future__ import annotations

import basix.ufl
import ufl

from dolfinx import fem
from gipsy_dolfinx import rotations as rot

__all__ = ["StoredRotationPoints", "director_gradient"]

#: the quadrature degrees of the shell's energy (:func:`.shell_forms.shell_forms`: full and reduced)
DEGREES = (4, 2)


def director_gradient(Lam, theta, d, G):
    """``grad(expm(theta) d_n)`` from ``Lam = expm(theta)``, ``d = Lam d_n`` and ``G = grad(d_n)`` (UFL).

    ``grad(Lam d_n) = skew(T(theta) grad(theta)) Lam d_n + Lam grad(d_n)``, column by column.
    """
    return -rot.skew(d) * (rot.tangent(theta) * ufl.grad(theta)) + Lam * G


class StoredRotationPoints:
    """The stored frame, director and director gradient at the quadrature points (see the module).

    Args:
        mesh: the shell's dolfinx mesh.
        rotations: the nodal rotations (:class:`.shell_rotations.NodalRotations`).
        director: the reference director ``D`` (a Function).
        frame: ``(E1, E2)``, the reference tangent frame (UFL, :func:`.shell_forms.local_frame`).
        jit_options: for the expressions' kernels.
    """

    def __init__(self, mesh, rotations, director, frame, jit_options: dict | None = None) -> None:
        Rn = rotations.field()
        phi = rotations.phi
        e1, e2 = frame
        dn = Rn * director
        G = -rot.skew(dn) * (rot.tangent(phi) * ufl.grad(phi)) + Rn * ufl.grad(director)
        t1, t2 = Rn * e1, Rn * e2
        packed = ufl.as_vector([t1[i] for i in range(3)] + [t2[i] for i in range(3)]
                               + [dn[i] for i in range(3)] + [G[i, j] for i in range(3) for j in range(3)])
        self._fields: dict[int, fem.Function] = {}
        self._expressions: list[tuple[fem.Function, fem.Expression]] = []
        for degree in DEGREES:
            element = basix.ufl.quadrature_element(mesh.basix_cell(), value_shape=(18,), scheme="default",
                                                   degree=degree)
            V = fem.functionspace(mesh, element)
            f = fem.Function(V, name=f"stored_rotation_q{degree}")
            points = V.element.interpolation_points
            points = points() if callable(points) else points
            self._fields[degree] = f
            self._expressions.append((f, fem.Expression(packed, points, jit_options=jit_options)))
        self.refresh()

    def refresh(self) -> None:
        """Evaluate the stored quantities anew (after the stored rotations changed)."""
        for f, expr in self._expressions:
            f.interpolate(expr)

    def terms(self, degree: int):
        """``(t1_n, t2_n, d_n, G)`` at the points of the rule of ``degree`` (UFL)."""
        P = self._fields[degree]
        return (ufl.as_vector([P[0], P[1], P[2]]), ufl.as_vector([P[3], P[4], P[5]]),
                ufl.as_vector([P[6], P[7], P[8]]),
                ufl.as_matrix([[P[9 + 3 * i + j] for j in range(3)] for i in range(3)]))
