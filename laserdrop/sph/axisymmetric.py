"""Axisymmetric (r, z) SPH-ALE: each particle of the meridional half-plane is a ring.

A particle at (r_i, z_i), r_i > 0, stands for the ring of area A_i in the (r, z) plane swept about
the z axis: its volume is V_i = 2 pi r_i A_i, its mass M_i = rho_i V_i, its momentum M_i u_i with
u = (u_r, u_z) (no swirl).  The particle set holds V (``w``), M (``m``) and M u (``mom``), so that
total mass and axial momentum are sums of what the update changes; ``area`` = V / (2 pi r) is
derived with the other primitives and is the weight of every 2D kernel sum (gradients, kernel
moment, shifting); h = h_factor A^(1/2).

Equations, integrated over a ring (finite-volume form; the SPH-ALE interface between i and j is the
surface of revolution at the pair's mid-radius r_ij, of area 2 pi r_ij times the planar face
2 A_i A_j |grad W_ij|, W the 2D kernel):

    dM_i/dt          = -sum_j 2 pi r_ij 2 A_i A_j |W'_ij| rho_E (u_E - u0) . n_ij
    d(M u)_i/dt      = -sum_j 2 pi r_ij 2 A_i A_j |W'_ij| [rho_E u_E (u_E - u0) . n_ij + p_E n_ij]
                       + 2 pi A_i p_i phi_i e_r                              (hoop source)
    dV_i/dt          = V_i [sum_j A_j (u_j - u_i) . grad_i W_ij / lam_i + u_r,i / r_i]   (flow)
                       + sum_j 2 pi r_ij 2 A_i A_j |W'_ij| (du_i + du_j) / 2 . n_ij      (shifting)

The hoop source is the volume integral of the geometric term p / r of the radial momentum
equation in cylindrical coordinates (the flux of p e_r through a ring's faces does not balance a
uniform pressure by itself).  Inside the liquid it carries the kernel moment phi = a_rr,i =
sum_j A_j (x_j - x_i)_r (grad_i W_ij)_r (1 for an exact kernel; a lattice with h = 1.3 dx gives
0.974): with it a uniform pressure is in balance exactly where the planar scheme's is, since
sum_j A_j r_ij grad_i W_ij = r_i sum_j A_j grad_i W_ij + (1/2) sum_j A_j (x_j - x_i) grad_i W_ij has the
radial part a_rr,i / 2 where the first sum vanishes (inside a lattice; the mirror ghosts complete it
next to the axis), and the pressure flux -2 pi 2 A_i p a_rr / 2 and the source cancel.  At a free
surface (the same blend as the volume rate's normalisation by lam,
:meth:`~laserdrop.sph.transport.Transport.inside`) phi goes to 1: there the exact hoop stretch u_r / r
of the ring's volume must be paid by the exact hoop force's work, 2 pi A_i p u_r (a ring flying
outward at the cut-off pressure with a moment-scaled force gains elastic energy from nothing, and a
moment-scaled stretch shrinks the rings' areas and smoothing lengths).  Not within a support of the axis
(:func:`near_axis`: phi = a_rr there, blended back over the next support): a free surface there is
normal to the axis (the poles, a sheet across it), the pressure flux sees the truncated kernel's a_rr,
and the exact source leaves p (1 - a_rr) / r unbalanced, growing as 1 / r: the innermost ring at the
pole of a ball in uniform tension is pulled onto the axis with 0.43 of its axial acceleration
(``tests/sph/test_axisymmetric.py``).  The hoop work's mismatch p u_r (1 - a_rr) is small there, since
u_r vanishes on the axis.

A fragment (a ring with almost no neighbours, kernel moment lam below :data:`FRAGMENT`) is a torus
whose cross-section the kernel does not resolve: a liquid torus flying outward thins (its volume
kept, its cross-section shrinking as 1 / r) and one flying inward thickens, by an internal flow that a
single particle cannot have.  With the exact stretch u_r / r instead its density follows r: a torn
ring flying inward stays at the cut-off, its hoop tension accelerating it onto the axis (8 km/s in a
droplet held at -1.9 GPa, then TPa on the axis).  So a fragment has neither hoop stretch nor hoop
source (:func:`fragment`, blended to resolved liquid by lam): its volume is kept, and it changes no
energy; it meets the axis through the pair with its own image (below), like a planar particle.

The flow part of dV/dt is the 3D divergence (the 2D one plus u_r / r) of the half-step velocity; the
shifting part has the form of the shifting velocity's mass flux (as in :mod:`laserdrop.sph.transport`),
so that shifting a uniform liquid moves mass and volume alike.  The MUSCL-Hancock predictor uses the
same 3D divergence.

The axis: the particles within a support of r = 0 get mirror ghosts at -r
(:mod:`laserdrop.sph.mirror`, plane x = 0 of the (r, z) plane), which complete the kernel there.  A
ring that crosses the axis in a step is its own image coming back: it is reflected (r and u_r change
sign; :mod:`laserdrop.sph.integrator`), which keeps mass, axial momentum and energy.
A pair (i, ghost of j) is ring i meeting ring j on the far side of the axis; its face lies at
radius |r_i - r_j| / 2 from the axis in the signed coordinate (x_i + x_j) / 2 = (r_i - r_j) / 2.
Two weights are used for such pairs (they agree, (r_i + r_j) / 2, for two real particles):

* the *symmetric* weight r_ij = (|x_i| + |x_j|) / 2 for the mass flux, the axial momentum and the
  shifting volume: the pair (i, ghost j) and its mirror partner (j, ghost i) then carry equal
  weights, so what i loses through the axis j gains, and mass and axial momentum are conserved to
  round-off;
* the *signed* weight (x_i + x_j) / 2 for the radial momentum: this keeps the kernel identity
  above (the mirrored set is linear in the signed coordinate), so the radial pressure balance holds
  next to the axis as it does elsewhere; radial momentum is not a conserved quantity.  The one
  exception is the pair of a ring and its own image (the two sides of one torus meeting on the
  axis): its signed weight is zero, yet the pair's 2D divergence compresses the ring as it moves
  onto the axis, so its face pressure would do no work for that compression (a fragment next to the
  axis is then compressed to TPa with energy from nothing).  That pair takes the symmetric weight r_i, and its
  part of the kernel moment, 2 r_i A_i |W'(2 r_i)|, is left out of the hoop source's a_rr, which
  keeps the uniform-pressure balance exact.

Where it is first order: the ring weights r_ij and the hoop term are exact for the ring volumes,
but a kernel two smoothing lengths wide spans radii from r - 2h to r + 2h, and near the axis
(r < 2h) the planar kernel's assumption that the ring is locally flat fails: there the scheme is
first order in h (as the axis treatment of Garcia-Senz, Relano, Cabezon & Bravo, MNRAS 392 (2009)
346, whose near-axis corrections of the kernel sums this mirror treatment replaces, and of
Omang, Borve & Trulsen, JCP 213 (2006) 391).  Away from the axis the ring form is the planar
SPH-ALE of the meridional plane with the exact ring measures, the finite-volume form for rings
that suits SPH-ALE (Vila's interfaces are surfaces; LLNL Spheral's RZ hydro weights by area the
same way).
"""

import taichi as ti

TWO_PI = 6.283185307179586
R_AXIS = 1e-30  # the radius a particle's area is divided by never falls below this [m]


@ti.func
def ring_weights(x_i, x_j):
    """(symmetric, signed) mid-radius of the pair [m]: equal for two real particles (r > 0)."""
    return 0.5 * (ti.abs(x_i[0]) + ti.abs(x_j[0])), 0.5 * (x_i[0] + x_j[0])


@ti.func
def area(w, x):
    """Meridional area [m^2] of a ring of volume ``w`` [m^3] at position ``x`` (x[0] = r)."""
    return w / (TWO_PI * ti.max(ti.abs(x[0]), R_AXIS))


FRAGMENT = (0.2, 0.4)  # kernel moment lam below [0]: a fragment, above [1]: resolved liquid, linear between


@ti.func
def near_axis(r, h):
    """1 within a support (2h, ``h`` [m]) of the axis, 0 beyond two supports, linear between: the weight
    of the kernel moment in the hoop source there (module docstring)."""
    return ti.min(ti.max(2.0 - 0.5 * ti.abs(r) / h, 0.0), 1.0)


@ti.func
def fragment(lam):
    """1 for a fragment (kernel moment ``lam`` below FRAGMENT[0]), 0 for resolved liquid (from FRAGMENT[1]),
    linear between: the share of a ring without hoop stretch and hoop source (module docstring)."""
    return ti.min(ti.max((FRAGMENT[1] - lam) / (FRAGMENT[1] - FRAGMENT[0]), 0.0), 1.0)
