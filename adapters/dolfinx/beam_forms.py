# SPDX-License-Identifier: GPL-3.0-or-later
"""UFL forms of the geometrically exact (Simo-Reissner) beam and of its linear (Timoshenko) variant.

The unknown ``w = (u, psi)`` has 6 components per node: ``u`` the total displacement and ``psi``
the *incremental* rotation vector of the current step (nonlinear model) or the total small rotation
(linear model).

Nonlinear kinematics (Simo & Vu-Quoc 1986/1988): the rotation is ``Q = exp(psi) Q_n`` with ``Q_n``
the rotation of the last converged step, and the curvature is
``kappa = Q_n^T axial(exp(psi)^T exp(psi)') + kappa_n``; ``Q_n`` and ``kappa_n`` are the model's
history at the quadrature points (:mod:`.beam_model` keeps and updates them). Strains in the
section frame ``D0 = [t0, e2, e3]`` of the reference axis::

    Gamma = D0^T (Q^T x' - t0),   K = D0^T kappa,
    W = 1/2 (EA G1^2 + GA2 G2^2 + GA3 G3^2) + 1/2 (GJ K1^2 + EI2 K2^2 + EI3 K3^2).

Shear locking is avoided by reduced (Gauss) integration of ``W``: 1 point for 2-node, 2 points for
3-node elements. Inertia is integrated exactly (2 resp. 3 points): ``rhoA u''`` and the spatial
rotational inertia ``J_s alpha + omega x J_s omega`` with ``J_s = Q J Q^T``, virtual rotations
``tangent(psi) dpsi``. The integrator's angular velocity and acceleration are expressed in the
frame of the last step (``Q_n A_{n+1}``); the forms turn them by ``exp(psi)`` into the current
frame (Simo & Vu-Quoc's Newmark update).

Linear variant: ``Gamma = D0^T (u' - psi x t0)``, ``K = D0^T psi'``.

Pure UFL: :class:`BeamForms` composes the forms from the model's mesh, section, test function and
history Functions; it builds no dolfinx object and compiles nothing (:class:`~.beam_model.BeamModel`
does, once).
"""

from __future__ import annotations

import ufl
from ufl.algorithms import expand_derivatives

from gipsy_dolfinx import rotations as rot

__all__ = ["BeamForms", "quadrature_degrees"]


def quadrature_degrees(degree: int) -> tuple[int, int]:
    """``(strain, inertia)`` quadrature degrees of elements of polynomial ``degree`` (1 or 2).

    Reduced (Gauss) integration of the strain energy: 1 point for 2-node, 2 points for 3-node
    elements; exact integration of the inertia: 2 resp. 3 points.
    """
    return (1 if degree == 1 else 3), 2 * degree


class BeamForms:
    """The beam's kinematics and forms at state expressions (UFL; see the module docstring).

    Args:
        msh: the interval mesh of the axis, embedded in 3D.
        section: the section's properties (``EA``, ``GA2``, ``GA3``, ``GJ``, ``EI2``, ``EI3``,
            ``rhoA``, ``rhoI2``, ``rhoI3``).
        nonlinear: the geometrically exact model (else the linear one).
        test: the test function of the beam's space.
        Qn: rotations ``Q_n`` (3x3) of the last converged step at the strain points.
        kn: curvatures ``kappa_n`` at the strain points.
        Qm: rotations ``Q_n`` at the inertia points.
        q_stiff: quadrature degree of the strain energy (see :func:`quadrature_degrees`).
        q_mass: quadrature degree of the inertia.
        orientation: a vector (a dolfinx Constant) that gives ``e2`` (its part normal to the
            axis); None: z, or x for elements within ~25 degrees of z.
    """

    def __init__(self, msh, section, nonlinear: bool, test, Qn, kn, Qm, q_stiff: int, q_mass: int,
                 orientation=None) -> None:
        self.msh = msh
        self.section = section
        self.nonlinear = nonlinear
        self.test = test
        self.Qn, self.kn, self.Qm = Qn, kn, Qm
        self.dx_s = ufl.Measure("dx", domain=msh, metadata={"quadrature_degree": q_stiff})
        self.dx_m = ufl.Measure("dx", domain=msh, metadata={"quadrature_degree": q_mass})
        # reference frame D0 = [t0, e2, e3] of the (piecewise straight) axis
        Jac = ufl.Jacobian(msh)
        t = ufl.as_vector([Jac[0, 0], Jac[1, 0], Jac[2, 0]])
        self.t0 = t / ufl.sqrt(ufl.dot(t, t))
        if orientation is not None:
            o = orientation
        else:  # per element: z, or x for elements within ~25 degrees of z
            o = ufl.conditional(
                ufl.lt(abs(self.t0[2]), 0.9), ufl.as_vector([0, 0, 1]), ufl.as_vector([1, 0, 0])
            )
        e2 = o - ufl.dot(o, self.t0) * self.t0
        e2 = e2 / ufl.sqrt(ufl.dot(e2, e2))
        self.D0 = ufl.as_matrix([[self.t0[i], e2[i], ufl.cross(self.t0, e2)[i]] for i in range(3)])

    # -- kinematics ---------------------------------------------------------------------------
    def d(self, f):
        """Derivative along the axis (arc length) of a vector or tensor expression."""
        return ufl.dot(ufl.grad(f), self.t0)

    def split(self, state):
        """``(u, psi)``: the displacement and rotation parts of a 6-component expression."""
        return (ufl.as_vector([state[i] for i in range(3)]), ufl.as_vector([state[i] for i in range(3, 6)]))

    def curvature(self, Lam):
        """``kappa = Q_n^T axial(Lam^T Lam') + kappa_n`` for the step rotation ``Lam = exp(psi)``."""
        return self.Qn.T * rot.axial(Lam.T * self.d(Lam)) + self.kn

    def strains(self, state):
        """Section strains ``(Gamma, K)`` in the frame D0 at a state expression (UFL)."""
        u, psi = self.split(state)
        if self.nonlinear:
            Lam = rot.expm(psi)
            Q = Lam * self.Qn
            gamma = Q.T * (self.t0 + self.d(u)) - self.t0
            kappa = self.curvature(Lam)
        else:
            gamma = self.d(u) - ufl.cross(psi, self.t0)
            kappa = self.d(psi)
        return self.D0.T * gamma, self.D0.T * kappa

    def strain_energy_density(self, state):
        """``W`` per unit length at a state expression (UFL)."""
        s = self.section
        g, k = self.strains(state)
        return 0.5 * (
            s.EA * g[0] ** 2
            + s.GA2 * g[1] ** 2
            + s.GA3 * g[2] ** 2
            + s.GJ * k[0] ** 2
            + s.EI2 * k[1] ** 2
            + s.EI3 * k[2] ** 2
        )

    def inertia_tensor(self, state):
        """The spatial rotational inertia per unit length ``J_s`` (constant ``J_0`` if linear)."""
        s = self.section
        Jm = ufl.as_matrix([[s.rhoI2 + s.rhoI3, 0, 0], [0, s.rhoI2, 0], [0, 0, s.rhoI3]])
        J0 = self.D0 * Jm * self.D0.T
        if not self.nonlinear:
            return J0
        _, psi = self.split(state)
        Q = rot.expm(psi) * self.Qm
        return Q * J0 * Q.T

    def virtual_rotation(self, state):
        """The spatial virtual rotation ``tangent(psi) dpsi`` of the test function (``dpsi`` if linear)."""
        _, dpsi = self.split(self.test)
        if not self.nonlinear:
            return dpsi
        _, psi = self.split(state)
        return rot.tangent(psi) * dpsi

    def to_current_frame(self, state, vec, transport: bool):
        """Carry a rotational rate of the integrator (expressed with ``Q_n``) to ``Q``: ``exp(psi) vec``.

        ``transport`` False (or the linear model): ``vec`` unchanged.
        """
        if not (self.nonlinear and transport):
            return vec
        _, psi = self.split(state)
        return rot.expm(psi) * vec

    def step_rotation(self, w):
        """``exp(psi)`` of the rotation part of ``w``."""
        _, psi = self.split(w)
        return rot.expm(psi)

    def updated_history(self, Lam):
        """The multiplicative update for the step rotation ``Lam`` (nonlinear model).

        Returns ``(stiff, LQm)``: ``(Lam Q_n, kappa)`` at the strain points as one vector of 12
        components (the 9 of ``Lam Q_n`` row by row, then ``kappa``), and ``Lam Q_m``.
        """
        kappa = self.curvature(Lam)
        LQn, LQm = Lam * self.Qn, Lam * self.Qm
        flat = [LQn[i, j] for i in range(3) for j in range(3)]
        return ufl.as_vector(flat + [kappa[i] for i in range(3)]), LQm

    # -- forms --------------------------------------------------------------------------------
    def internal_form(self, state, z) -> ufl.Form:
        """Virtual work of the internal forces at ``state``; ``z`` a placeholder Function on the space."""
        form = expand_derivatives(ufl.derivative(self.strain_energy_density(z) * self.dx_s, z, self.test))
        return ufl.replace(form, {z: state})

    def internal_virtual_work(self, state) -> ufl.Form:
        """The virtual work of :meth:`internal_form` written out (nonlinear model), a cheaper kernel.

        With the stress resultants ``N = C Gamma``, ``M = D K`` (section frame) and the spatial
        virtual rotation ``dtheta = tangent(psi) dpsi``, the variations of the strains are
        ``D0^T Q^T (du' + x' x dtheta)`` and ``D0^T Q^T dtheta'`` (Simo & Vu-Quoc 1986: for
        ``dLam = skew(dtheta) Lam``, ``d axial(Lam^T Lam') = Lam^T dtheta'``), so
        ``dW = N . dGamma + M . dK``: the same function as the derivative of ``W`` that UFL takes in
        :meth:`internal_form`, equal to it to rounding (``tests/beam/test_beam_virtual_work.py``),
        whose compiled kernel does not differentiate ``exp(psi)'`` and costs half as much.
        """
        if not self.nonlinear:
            raise ValueError("internal_virtual_work: given the linear model, expected the nonlinear one")
        s = self.section
        u, psi = self.split(state)
        du, dpsi = self.split(self.test)
        Lam = rot.expm(psi)
        Q = Lam * self.Qn
        xp = self.t0 + self.d(u)
        g = self.D0.T * (Q.T * xp - self.t0)
        k = self.D0.T * self.curvature(Lam)
        N = ufl.as_vector([s.EA * g[0], s.GA2 * g[1], s.GA3 * g[2]])
        M = ufl.as_vector([s.GJ * k[0], s.EI2 * k[1], s.EI3 * k[2]])
        dth = rot.tangent(psi) * dpsi
        dg = self.D0.T * (Q.T * (self.d(du) + ufl.cross(xp, dth)))
        dk = self.D0.T * (Q.T * self.d(dth))
        return (ufl.dot(N, dg) + ufl.dot(M, dk)) * self.dx_s

    def mass_form(self, state, a, transport: bool) -> ufl.Form:
        """Inertia ``rhoA a_u . du + dtheta . J_s alpha`` (linear in ``a``)."""
        au, aw = self.split(a)
        aw = self.to_current_frame(state, aw, transport)
        du, _ = self.split(self.test)
        J = self.inertia_tensor(state)
        return (
            self.section.rhoA * ufl.dot(au, du) + ufl.dot(self.virtual_rotation(state), J * aw)
        ) * self.dx_m

    def gyroscopic_form(self, state, v, transport: bool) -> ufl.Form | None:
        """``dtheta . (omega x J_s omega)`` (nonlinear model only)."""
        if not self.nonlinear:
            return None
        _, om = self.split(v)
        om = self.to_current_frame(state, om, transport)
        J = self.inertia_tensor(state)
        return ufl.dot(self.virtual_rotation(state), ufl.cross(om, J * om)) * self.dx_m

    def external_form(self, q, g) -> ufl.Form:
        """Distributed loads ``q`` [N/m] and gravity ``g`` [m/s^2]."""
        du, _ = self.split(self.test)
        return ufl.dot(q + self.section.rhoA * g, du) * self.dx_m

    def energy_forms(self, v, state) -> tuple[ufl.Form, ufl.Form]:
        """``(kinetic, strain)`` energy forms of the velocity ``v`` and the state ``state``."""
        vu, om = self.split(v)
        ke = (
            0.5
            * (self.section.rhoA * ufl.dot(vu, vu) + ufl.dot(om, self.inertia_tensor(state) * om))
            * self.dx_m
        )
        se = self.strain_energy_density(state) * self.dx_s
        return ke, se

    def momentum_forms(self, v, state) -> list[ufl.Form]:
        """The 3 components of the linear and then the 3 of the angular momentum about the origin."""
        vu, om = self.split(v)
        x = ufl.SpatialCoordinate(self.msh) + self.split(state)[0]
        lin = self.section.rhoA * vu
        ang = ufl.cross(x, lin) + self.inertia_tensor(state) * om
        return [c[i] * self.dx_m for c in (lin, ang) for i in range(3)]
