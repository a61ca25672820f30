# SPDX-License-Identifier: GPL-3.0-or-later
"""UFL forms of the geometrically nonlinear Reissner-Mindlin (Naghdi) shell.

Kinematics (Simo-Fox type, on the reference mesh; no analytic parametrisation):

- the unknown is ``q = (u, theta)`` on 6-node triangles: the mid-surface displacement ``u``
  (P2, or P2 enriched by the cubic bubble, P2 + B3, with ``ShellSpec.bubble``) and the rotation
  vector ``theta`` (P2), three components each: in the nonlinear model the incremental rotation
  of the step, relative to the nodal rotations ``R_n`` of the last converged step (``rotation_n``,
  :mod:`.shell_rotations`; singularity-free), in the linear model the (small) total rotation;
- at each quadrature point an orthonormal tangent frame ``E1, E2`` and the normal ``E3`` come from
  the Jacobian of the (curved, quadratic) cell; the reference director ``D`` is the cell normal
  interpolated per cell (discontinuous P2), so folds between cells are allowed: only the rotation
  is continuous, exactly like the rotation-based shells that handle kinks;
- the deformed director is ``d = Lambda D``, ``Lambda = expm(theta) R_n`` with the exponential map
  ``expm(theta) = I + a S + b S^2``, ``S = skew(theta)``, ``a = sin|t|/|t|``, ``b = (1 - cos|t|)/|t|^2``
  (series for small angles, so the derivatives stay finite at theta = 0; :func:`.rotations.expm`);
- strains in the local frame, alpha, beta in {1, 2}, ``F_a = dphi/ds_a``:
  membrane ``e_ab = (F_a.F_b - d_ab)/2`` (Green-Lagrange), shear ``g_a = F_a.d - E_a.D``,
  bending ``k_ab = sym(F_a.d_,b) - sym(E_a.D_,b)``, drilling ``w = (t2.F1 - t1.F2)/2`` with
  ``t_a = Lambda E_a``; all vanish under rigid motions of any size;
- resultants of an isotropic plane-stress material: N = t C e, M = t^3/12 C k, Q = 5/6 mu t g,
  and a drilling penalty of stiffness ``drill * E t^3 / h^2`` (h the cell diameter);
- shear and membrane locking are treated by PSRI (Arnold-Brezzi partial selective reduced
  integration): a fraction alpha = t^2/h^2 of the membrane, shear and drilling energy is
  integrated fully (degree 4, six points), the rest with the three-point rule (degree 2)
  (``locking="psri"``; ``reduced`` is alpha = 0, ``full`` alpha = 1). The bubble is what makes
  the reduced part effective against membrane locking (the strains of plain P2 on a flat cell
  are linear, which the three-point rule integrates exactly); PSRI's fully integrated fraction
  holds the bubble's weakly constrained modes, but weakly when t << h (the reason the bubble is
  not the default). ``locking="mitc"`` instead ties the membrane and shear strains (assumed
  strains of the MITC kind, :mod:`.shell_assumed_strain`), integrated fully.
  tests/shell/README.md compares the options on the obstacle course.

The linear model uses the same measures linearised at q = 0 (so its energy is the second
variation of the nonlinear energy there), written out explicitly for cheap kernels.

Pure UFL: the forms are composed from the model's mesh, unknown, director, cell size and constants
(built in :mod:`.shell_model`); nothing here builds a dolfinx object or compiles a form.
"""

from __future__ import annotations

from dataclasses import dataclass

import ufl

from gipsy_dolfinx import rotations as rot
from gipsy_dolfinx.shell_assumed_strain import assumed_strains
from gipsy_dolfinx.shell_stored_points import director_gradient

__all__ = ["ShellForms", "shell_forms", "local_frame"]


def _normalize(v):
    return v / ufl.sqrt(ufl.dot(v, v))


def local_frame(mesh):
    """Orthonormal (E1, E2, E3) from the cell Jacobian; E3 is the cell normal."""
    J = ufl.Jacobian(mesh)
    t1 = ufl.as_vector([J[0, 0], J[1, 0], J[2, 0]])
    t2 = ufl.as_vector([J[0, 1], J[1, 1], J[2, 1]])
    e3 = _normalize(ufl.cross(t1, t2))
    e1 = _normalize(t1)
    e2 = ufl.cross(e3, e1)
    return e1, e2, e3


@dataclass
class ShellForms:
    """The energies of a shell, as UFL forms in the unknown ``q``."""

    strain_energy: ufl.Form
    kinetic_density: object  # callable (qdot) -> UFL form, kinetic energy of a velocity field
    mass_form: object  # callable (v, w) -> bilinear mass form
    frame: tuple


def _plane_stress(e, lam_ps, mu):
    return lam_ps * ufl.tr(e) * ufl.Identity(2) + 2 * mu * e


def _strains(Es, F, D, dD, d, dd):
    """Green-Lagrange membrane strain, shear strain and curvature change (nonlinear model)."""
    eps = ufl.as_matrix(
        [[0.5 * (ufl.dot(F[a], F[b]) - (1.0 if a == b else 0.0)) for b in range(2)] for a in range(2)]
    )
    gam = ufl.as_vector([ufl.dot(F[a], d) - ufl.dot(Es[a], D) for a in range(2)])
    kap = ufl.as_matrix(
        [
            [
                0.5 * (ufl.dot(F[a], dd[b]) + ufl.dot(F[b], dd[a]))
                - 0.5 * (ufl.dot(Es[a], dD[b]) + ufl.dot(Es[b], dD[a]))
                for b in range(2)
            ]
            for a in range(2)
        ]
    )
    return eps, gam, kap


def _nonlinear_measures(Es, du, D, dD, Lam, theta, stored):
    """``(eps, gam, kap, drl)`` with the stored rotation's quantities at the points (``stored``).

    ``stored = (t1_n, t2_n, d_n, G)`` of :meth:`.shell_stored_points.StoredRotationPoints.terms`;
    ``Lam = expm(theta)``, the step's rotation.
    """
    t1n, t2n, dn, G = stored
    d = Lam * dn
    F = [Ea + dua for Ea, dua in zip(Es, du, strict=True)]
    gd = director_gradient(Lam, theta, d, G)
    dd = [gd * Ea for Ea in Es]
    eps, gam, kap = _strains(Es, F, D, dD, d, dd)
    drl = 0.5 * (ufl.dot(Lam * t2n, F[0]) - ufl.dot(Lam * t1n, F[1]))
    return eps, gam, kap, drl


def shell_forms(
    mesh,
    q,
    director,
    h,
    thickness,
    young,
    poisson,
    density,
    drill: float = 1.0,
    linear: bool = False,
    locking: str = "psri",
    rotation_n=None,
    bubble: bool = False,
    stored_points=None,
) -> ShellForms:
    """Build the strain energy (PSRI) and the mass of the shell.

    Args:
        mesh: dolfinx mesh of the reference surface (quadratic triangles in 3D).
        q: dolfinx Function of the blocked P2 space with 6 components (u, theta).
        director: reference director D, a discontinuous P2 vector Function.
        h: cell size (DG0 Function, see :func:`.shell_model.cell_size`).
        thickness: shell thickness [m] (a number or a dolfinx Constant, as the next three).
        young: Young's modulus [Pa].
        poisson: Poisson's ratio.
        density: mass density [kg/m^3].
        drill: factor of the drilling stiffness E t^3 / h^2.
        linear: use the strain measures linearised at q = 0 (the small-displacement model; its
            energy is the second variation of the nonlinear one at q = 0).
        locking: how the membrane, shear and drilling energies are integrated: ``psri`` (the
            default: a fraction t^2/h^2 with six points, the rest with three), ``mitc`` (tied
            membrane and shear strains, :func:`.shell_assumed_strain.assumed_strains`), ``reduced`` (all
            with three points) or ``full`` (all with six: locks; a reference for comparisons).
        rotation_n: the stored rotation of the last converged step, a UFL 3 x 3 expression
            (:meth:`.shell_rotations.NodalRotations.field`); then ``theta`` is the step's incremental
            rotation and the rotation is ``expm(theta) R_n``. None: ``theta`` is the total
            rotation vector (nonlinear model only).
        bubble: the displacement is P2 + cubic bubble (for ``mitc``, whose tying expands it).
        stored_points: with ``rotation_n``, its quantities evaluated at the quadrature points
            once per step (:class:`.shell_stored_points.StoredRotationPoints`): the same energy,
            a cheaper kernel (nonlinear model, ``psri``, ``reduced`` or ``full``).
    """
    t, E, nu, rho = thickness, young, poisson, density
    mu = E / (2 * (1 + nu))
    lam_ps = E * nu / (1 - nu * nu)
    e1, e2, e3 = local_frame(mesh)
    Es = (e1, e2)
    u = ufl.as_vector([q[0], q[1], q[2]])
    theta = ufl.as_vector([q[3], q[4], q[5]])
    D = director
    gu = ufl.grad(u)
    gD = ufl.grad(D)
    du = [gu * Ea for Ea in Es]
    dD = [gD * Ea for Ea in Es]
    if linear:
        # the same measures linearised at q = 0 (d ~ D + theta x D, t_a ~ E_a + theta x E_a)
        c = ufl.cross(theta, D)
        gc = ufl.grad(c)
        dc = [gc * Ea for Ea in Es]
        eps = ufl.as_matrix(
            [[0.5 * (ufl.dot(Es[a], du[b]) + ufl.dot(Es[b], du[a])) for b in range(2)] for a in range(2)]
        )
        gam = ufl.as_vector([ufl.dot(du[a], D) + ufl.dot(Es[a], c) for a in range(2)])
        kap = ufl.as_matrix(
            [
                [
                    0.5
                    * (
                        ufl.dot(du[a], dD[b])
                        + ufl.dot(Es[a], dc[b])
                        + ufl.dot(du[b], dD[a])
                        + ufl.dot(Es[b], dc[a])
                    )
                    for b in range(2)
                ]
                for a in range(2)
            ]
        )
        drl = 0.5 * (
            ufl.dot(ufl.cross(theta, e2), e1)
            + ufl.dot(e2, du[0])
            - ufl.dot(ufl.cross(theta, e1), e2)
            - ufl.dot(e1, du[1])
        )
    else:
        Lam = rot.expm(theta, guard=1e-30, norm_squared=True)
        if stored_points is not None:  # the measures per rule, from the stored quantities there
            measures = {deg: _nonlinear_measures(Es, du, D, dD, Lam, theta, stored_points.terms(deg))
                        for deg in (4, 2)}
            eps, gam, kap, drl = measures[4]
        else:
            if rotation_n is not None:  # incremental: the rotation is expm(theta) R_n
                Lam = Lam * rotation_n
            d = Lam * D
            F = [Ea + dua for Ea, dua in zip(Es, du, strict=True)]
            gd = ufl.grad(d)
            dd = [gd * Ea for Ea in Es]
            eps, gam, kap = _strains(Es, F, D, dD, d, dd)
            t1, t2 = Lam * e1, Lam * e2
            drl = 0.5 * (ufl.dot(t2, F[0]) - ufl.dot(t1, F[1]))

    if locking == "mitc":  # tied membrane and shear strains (:mod:`.shell_assumed_strain`)
        if not linear:
            # its nonlinear forms (24 MB of C for the Jacobian) did not compile within 45 min here,
            # and they predate the incremental rotations: refused in the scene (structures[i].locking)
            raise ValueError("given locking='mitc' with the nonlinear model, expected the linear model")
        eps, gam = assumed_strains(mesh, u, theta, D, Es, None, cubic=bubble)
        alpha = 1.0
    elif locking == "psri":
        alpha = ufl.min_value(t * t / (h * h), 1.0)
    elif locking == "reduced":
        alpha = 0.0
    elif locking == "full":
        alpha = 1.0
    else:
        raise ValueError(f"given locking={locking!r}, expected mitc, psri, reduced or full")
    def densities(eps, gam, kap, drl):
        """The membrane, bending, shear and drilling energy densities."""
        return (0.5 * t * ufl.inner(_plane_stress(eps, lam_ps, mu), eps),
                0.5 * t**3 / 12 * ufl.inner(_plane_stress(kap, lam_ps, mu), kap),
                0.5 * (5.0 / 6.0) * mu * t * ufl.dot(gam, gam),
                0.5 * drill * E * t**3 / (h * h) * drl * drl)

    psi_m, psi_b, psi_s, psi_d = densities(eps, gam, kap, drl)
    dx_f = ufl.Measure("dx", domain=mesh, metadata={"quadrature_degree": 4})
    dx_r = ufl.Measure("dx", domain=mesh, metadata={"quadrature_degree": 2})
    if locking == "mitc":  # the tied membrane strain is P1 in X: three points integrate it
        energy = (psi_b + psi_s + psi_d) * dx_f + psi_m * dx_r
    elif not linear and stored_points is not None:  # each rule reads its own stored quantities
        pm2, _, ps2, pd2 = densities(*measures[2])
        energy = (psi_b + alpha * (psi_m + psi_s + psi_d)) * dx_f + (1 - alpha) * (pm2 + ps2 + pd2) * dx_r
    else:
        psi_r = psi_m + psi_s + psi_d
        energy = (psi_b + alpha * psi_r) * dx_f + (1 - alpha) * psi_r * dx_r

    def mass_form(v, w):
        vu = ufl.as_vector([v[0], v[1], v[2]])
        wu = ufl.as_vector([w[0], w[1], w[2]])
        vt = ufl.as_vector([v[3], v[4], v[5]])
        wt = ufl.as_vector([w[3], w[4], w[5]])
        return (rho * t * ufl.dot(vu, wu) + rho * t**3 / 12 * ufl.dot(vt, wt)) * dx_f

    def kinetic(qdot):
        return 0.5 * mass_form(qdot, qdot)

    return ShellForms(energy, kinetic, mass_form, (e1, e2, e3))
