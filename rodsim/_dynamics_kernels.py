"""Compiled kernels of rod dynamics on the discrete rod of :mod:`rodsim.kernels`.

State
-----
``x`` (n+1, 3) node positions and ``v`` (n+1, 3) node velocities (lab, m and m/s); ``Q``
(n, 3, 3) element directors as rows (as in :mod:`rodsim.kernels`) and ``om`` (n, 3) element
angular velocities in the material frame (rad/s), so that ``d/dt Q = -[om]x Q``. Node 0 is
clamped; with PyElastica's clamp (``clamp_joint`` false) element 0 is held too.

The same residual
-----------------
The elastic torques are :func:`rodsim.kernels.torque_residual`, the static solver's torque
balance, fed with the internal forces that the constitutive law gives at the current positions
(``N_i = Q_i^T K (w_i - e3 - sigma0_i)``, over the dilatation for the ``pyelastica`` law);
it recovers the same stretches ``w_i`` from them. The node forces are ``N_i - N_{i-1}``. At
rest the dynamic residual is therefore the static one, and a damped run ends on the static
solver's equilibrium.

Implicit midpoint on SO(3)
--------------------------
Unknowns per element ``i`` (one block of 6): its rotation increment ``theta_i`` (material
frame, rad) and the displacement ``dx_{i+1}`` of its distal node (m). With
``Q' = exp(-[theta])Q`` and ``x' = x + dx``, the midpoint configuration is
``Q_m = exp(-[theta/2])Q``, ``x_m = x + dx/2``; velocities follow from
``v' = 2 dx / h - v`` and ``om' = 2 theta / h - om`` (Simo and Wong 1991: the convected
angular velocities average to ``theta / h``). The equations are, per node and element::

    m (v' - v) / h = F(x_m, Q_m) + F_ext(t + h/2) - alpha m dx / h
    (exp([theta/2]) pi' - exp(-[theta/2]) pi) / h = T(x_m, Q_m) - alpha J theta / (h e^p)

with ``pi = J om / e^p`` the body angular momentum (``p = 1`` for the ``pyelastica`` law, as
PyElastica, else 0). Stiffness-proportional (Kelvin-Voigt) damping adds ``beta K dw/dt`` and
``beta B dkappa/dt`` to the stresses, with the strain rates taken over the step; it enters
:func:`torque_residual` as a shift of the rest strains. Newton runs on the 6 x 6
block-tridiagonal Jacobian (coloured finite differences; a second lower band for the
``pyelastica`` law), factorised by a block LU sweep and reused across steps (moved to a new
step size by its inertia part).

Generalised-alpha on SO(3)
--------------------------
The same unknowns ``u = h Delta q``, the equations of motion at the step's end in
acceleration form (:func:`galpha_residual`, :func:`galpha_kinematics`): Chung and Hulbert's
scheme in Arnold and Bruls' form on the Lie group, which damps the modes far above ``1 / h``
by the spectral radius ``rho_inf`` per step. Both schemes share the Newton iteration, the
tangent and its factorisation (:func:`step_residual` dispatches on ``coef[0]``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rodsim.kernels import (
    _combine,
    _matvec,
    relative_rotation_vector,
    rotation_matrix,
    torque_residual,
)

#: Unknowns per block: the element's rotation increment and its distal node's displacement.
BLOCK = 6
#: Finite-difference step of the Jacobian columns: rad for rotations, times the shortest
#: element length for displacements.
FD_STEP = 1.0e-8

#: Rod lengths between clamp and tip at which an explicit run counts as diverged.
DIVERGED = 100.0

#: Implicit schemes (``coef[0]``)
MIDPOINT = 0
GENERALIZED_ALPHA = 1

# Newton outcomes of one implicit step
STEP_OK = 0
STEP_NO_CONVERGENCE = 1
STEP_SINGULAR = 2
STEP_NO_STRETCH = 3


@njit(cache=True)
def _copy(src, dst):
    """``dst[:] = src`` for (m, k) arrays, as a loop: numba's broadcasting assignment would
    compile its shape checks and error messages at every use."""
    for i in range(src.shape[0]):
        for a in range(src.shape[1]):
            dst[i, a] = src[i, a]


@njit(cache=True)
def loads_from_parameters(basis, p):
    """``(node_forces (n+1, 3), tip_moment (3,), kappa0 (n, 3), sigma0 (n, 3))`` at the load
    parameters ``p`` (``p[0] = 1`` for the base) of a :meth:`rodsim.LoadFamily.basis`."""
    forces, moment, kappa0, sigma0 = basis
    return _combine(forces, p), _combine(moment, p), _combine(kappa0, p), _combine(sigma0, p)


@njit(cache=True)
def parameters_at(times, values, t):
    """Load parameters (with the leading 1) of a piecewise-linear history at time ``t``.

    Constant before the first and after the last time; where two times are equal the history
    jumps and the later value holds from that time on.
    """
    k = values.shape[1]
    p = np.empty(k + 1)
    p[0] = 1.0
    m = times.shape[0]
    if t >= times[m - 1]:
        for a in range(k):
            p[a + 1] = values[m - 1, a]
        return p
    if t < times[0]:
        for a in range(k):
            p[a + 1] = values[0, a]
        return p
    j = 0
    while times[j + 1] <= t:
        j += 1
    span = times[j + 1] - times[j]
    s = (t - times[j]) / span
    for a in range(k):
        p[a + 1] = (1.0 - s) * values[j, a] + s * values[j + 1, a]
    return p


@njit(cache=True)
def strains(rod_data, x, Q, w, kappa):
    """Stretch vectors ``w_i = Q_i (x_{i+1} - x_i) / l_i`` and joint curvatures
    ``kappa_j = -log(Q_j Q_{j-1}^T) / D_j`` (1/m; zero on PyElastica's clamped joint 0)."""
    rest_lengths, _, _, joint_lengths, base_frame, clamp_joint, _ = rod_data
    n = Q.shape[0]
    d = np.empty(3)
    for i in range(n):
        for a in range(3):
            d[a] = (x[i + 1, a] - x[i, a]) / rest_lengths[i]
        _matvec(Q[i], d, w[i])
    first = 0 if clamp_joint else 1
    kappa[:first] = 0.0
    rel = np.empty(3)
    for j in range(first, n):
        relative_rotation_vector(base_frame if j == 0 else Q[j - 1], Q[j], rel)
        for a in range(3):
            kappa[j, a] = rel[a] / joint_lengths[j]


@njit(cache=True)
def internal_loads(rod_data, kappa0, sigma0, tip_moment, x, Q, w, N, force, torque):
    """Node forces (lab, N) and element torques (material, N m, tip moment included) of the
    rod at ``(x, Q)``; False when the stretch law has no solution.

    ``force[j] = N_j - N_{j-1}`` (``force[0]`` is the clamp's share); ``torque`` is
    :func:`rodsim.kernels.torque_residual` (zero on a clamped element 0).
    """
    rest_lengths, shear_stretch, _, _, _, clamp_joint, pyel = rod_data
    n = Q.shape[0]
    d = np.empty(3)
    stress = np.empty(3)
    for i in range(n):
        for a in range(3):
            d[a] = (x[i + 1, a] - x[i, a]) / rest_lengths[i]
        _matvec(Q[i], d, w[i])
        e = np.sqrt(w[i, 0] ** 2 + w[i, 1] ** 2 + w[i, 2] ** 2) if pyel else 1.0
        for a in range(3):
            rest = sigma0[i, a] + (1.0 if a == 2 else 0.0)
            stress[a] = shear_stretch[i, a] * (w[i, a] - rest) / e
        for a in range(3):
            N[i, a] = Q[i, 0, a] * stress[0] + Q[i, 1, a] * stress[1] + Q[i, 2, a] * stress[2]
    first = 0 if clamp_joint else 1
    torque[:first] = 0.0
    if not torque_residual(rod_data, (kappa0, sigma0, N, tip_moment), Q, w, torque[first:]):
        return False
    for a in range(3):
        force[0, a] = N[0, a]
        force[n, a] = -N[n - 1, a]
    for j in range(1, n):
        for a in range(3):
            force[j, a] = N[j, a] - N[j - 1, a]
    return True


@njit(cache=True)
def strain_energy(rod_data, kappa0, sigma0, x, Q):
    """Elastic energy, J: ``1/2 sum l (w - e3 - sigma0).K(...) + 1/2 sum D (kappa - kappa0).B(...)``
    (PyElastica's shear and bending energies for the ``pyelastica`` law)."""
    rest_lengths, shear_stretch, bend_twist, joint_lengths, _, clamp_joint, _ = rod_data
    n = Q.shape[0]
    w = np.empty((n, 3))
    kappa = np.empty((n, 3))
    strains(rod_data, x, Q, w, kappa)
    energy = 0.0
    for i in range(n):
        for a in range(3):
            s = w[i, a] - sigma0[i, a] - (1.0 if a == 2 else 0.0)
            energy += 0.5 * rest_lengths[i] * shear_stretch[i, a] * s * s
    first = 0 if clamp_joint else 1
    for j in range(first, n):
        for a in range(3):
            s = kappa[j, a] - kappa0[j, a]
            energy += 0.5 * joint_lengths[j] * bend_twist[j, a] * s * s
    return energy


@njit(cache=True)
def kinetic_energy(model, x, v, Q, om):
    """``1/2 sum m v.v + 1/2 sum om.J om / e^p``, J."""
    rod_data, mass, inertia, _, _, dil = model
    n = Q.shape[0]
    energy = 0.0
    for j in range(n + 1):
        energy += 0.5 * mass[j] * (v[j, 0] ** 2 + v[j, 1] ** 2 + v[j, 2] ** 2)
    w = np.empty((n, 3))
    kappa = np.empty((n, 3))
    strains(rod_data, x, Q, w, kappa)
    for i in range(n):
        scale = 1.0
        if dil:
            scale = 1.0 / np.sqrt(w[i, 0] ** 2 + w[i, 1] ** 2 + w[i, 2] ** 2)
        for a in range(3):
            energy += 0.5 * inertia[i, a] * om[i, a] ** 2 * scale
    return energy


@njit(cache=True)
def load_potential(node_forces, x):
    """Potential of the dead node forces, ``-sum F_j . x_j``, J."""
    energy = 0.0
    for j in range(x.shape[0]):
        for a in range(3):
            energy -= node_forces[j, a] * x[j, a]
    return energy


@njit(cache=True)
def _rotate(q, theta, scale, out):
    """``out = exp(-[scale theta]x) q`` (a body-frame rotation of the directors ``q``; ``out``
    must not be ``q``). Rodrigues' formula written out, as :func:`rodsim.kernels.rotation_matrix`
    with the vector ``-scale theta``."""
    v0, v1, v2 = -scale * theta[0], -scale * theta[1], -scale * theta[2]
    angle = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    if angle < 1e-300:
        _copy(q, out)
        return
    k0, k1, k2 = v0 / angle, v1 / angle, v2 / angle
    s, c = np.sin(angle), 1.0 - np.cos(angle)
    r00 = 1.0 - c * (k1 * k1 + k2 * k2)
    r11 = 1.0 - c * (k0 * k0 + k2 * k2)
    r22 = 1.0 - c * (k0 * k0 + k1 * k1)
    r01, r10 = -s * k2 + c * k0 * k1, s * k2 + c * k0 * k1
    r02, r20 = s * k1 + c * k0 * k2, -s * k1 + c * k0 * k2
    r12, r21 = -s * k0 + c * k1 * k2, s * k0 + c * k1 * k2
    for b in range(3):
        q0, q1, q2 = q[0, b], q[1, b], q[2, b]
        out[0, b] = r00 * q0 + r01 * q1 + r02 * q2
        out[1, b] = r10 * q0 + r11 * q1 + r12 * q2
        out[2, b] = r20 * q0 + r21 * q1 + r22 * q2


@njit(cache=True)
def accelerations(model, loads, x, v, Q, om, acc, alpha):
    """Node accelerations (lab, m/s^2) and angular accelerations (material, rad/s^2) of the
    continuous equations at a state, mass-proportional damping included (PyElastica's form:
    ``J/e^p d(om)/dt = T + (J om / e^p) x om [+ (J om / e) de/dt / e] - alpha J om / e^p``).
    Returns False when the stretch law has no solution."""
    rod_data, mass, inertia, alpha_m, _, dil = model
    node_forces, tip_moment, kappa0, sigma0 = loads
    rest_lengths = rod_data[0]
    n = Q.shape[0]
    w = np.empty((n, 3))
    N = np.empty((n, 3))
    force = np.empty((n + 1, 3))
    torque = np.empty((n, 3))
    if not internal_loads(rod_data, kappa0, sigma0, tip_moment, x, Q, w, N, force, torque):
        return False
    acc[0] = 0.0
    for j in range(1, n + 1):
        for a in range(3):
            acc[j, a] = (force[j, a] + node_forces[j, a]) / mass[j] - alpha_m * v[j, a]
    first = 1 if not rod_data[5] else 0
    alpha[:first] = 0.0
    jw = np.empty(3)
    for i in range(first, n):
        e = np.sqrt(w[i, 0] ** 2 + w[i, 1] ** 2 + w[i, 2] ** 2) if dil else 1.0
        for a in range(3):
            jw[a] = inertia[i, a] * om[i, a] / e
        rate = 0.0
        if dil:
            length = 0.0
            dot = 0.0
            for a in range(3):
                dxa = x[i + 1, a] - x[i, a]
                length += dxa * dxa
                dot += dxa * (v[i + 1, a] - v[i, a])
            rate = dot / (np.sqrt(length) * rest_lengths[i]) / e
        total0 = torque[i, 0] + jw[1] * om[i, 2] - jw[2] * om[i, 1] + jw[0] * rate
        total1 = torque[i, 1] + jw[2] * om[i, 0] - jw[0] * om[i, 2] + jw[1] * rate
        total2 = torque[i, 2] + jw[0] * om[i, 1] - jw[1] * om[i, 0] + jw[2] * rate
        alpha[i, 0] = total0 * e / inertia[i, 0] - alpha_m * om[i, 0]
        alpha[i, 1] = total1 * e / inertia[i, 1] - alpha_m * om[i, 1]
        alpha[i, 2] = total2 * e / inertia[i, 2] - alpha_m * om[i, 2]
    return True


@njit(cache=True)
def midpoint_residual(model, loads, state, h, u, out):
    """Residual of the implicit midpoint step (N per node, N m per element) into ``out``
    (n, 6), for the unknowns ``u`` (n, 6) = (theta_i, dx_{i+1}); False when the stretch law
    has no solution at the midpoint. ``state = (x, v, Q, om, w, kappa)`` at the step's start
    (``w``, ``kappa`` its strains)."""
    rod_data, mass, inertia, alpha_m, beta, dil = model
    node_forces, tip_moment, kappa0, sigma0 = loads
    x, v, Q, om, w_old, kappa_old = state
    clamp_joint = rod_data[5]
    n = Q.shape[0]
    first = 0 if clamp_joint else 1
    xm = np.empty((n + 1, 3))
    qm = np.empty((n, 3, 3))
    rps = np.empty((n, 3, 3))
    half = np.empty(3)
    for a in range(3):
        xm[0, a] = x[0, a]
    for j in range(1, n + 1):
        for a in range(3):
            xm[j, a] = x[j, a] + 0.5 * u[j - 1, 3 + a]
    for i in range(n):
        if i < first:
            _copy(Q[i], qm[i])
        else:
            for a in range(3):
                half[a] = 0.5 * u[i, a]
            rotation_matrix(half, rps[i])  # exp([theta/2]); its transpose is exp(-[theta/2])
            for a in range(3):
                for b in range(3):
                    qm[i, a, b] = (rps[i, 0, a] * Q[i, 0, b] + rps[i, 1, a] * Q[i, 1, b]
                                   + rps[i, 2, a] * Q[i, 2, b])
    w_new = np.empty((n, 3))
    kappa_new = np.empty((n, 3))
    if beta > 0.0:
        xn = np.empty((n + 1, 3))
        qn = np.empty((n, 3, 3))
        for a in range(3):
            xn[0, a] = x[0, a]
        for j in range(1, n + 1):
            for a in range(3):
                xn[j, a] = x[j, a] + u[j - 1, 3 + a]
        for i in range(n):
            if i < first:
                _copy(Q[i], qn[i])
            else:
                _rotate(Q[i], u[i, 0:3], 1.0, qn[i])
        strains(rod_data, xn, qn, w_new, kappa_new)
    # the dilatation at the end, |x_{i+1} - x_i| / l_i, needs no rotation
    e_end = np.ones(n)
    if dil:
        for i in range(n):
            s = 0.0
            for a in range(3):
                lower = u[i - 1, 3 + a] if i > 0 else 0.0
                d = x[i + 1, a] + u[i, 3 + a] - x[i, a] - lower
                s += d * d
            e_end[i] = np.sqrt(s) / rod_data[0][i]
    sig = sigma0
    kap = kappa0
    if beta > 0.0:
        sig = np.empty((n, 3))
        kap = np.empty((n, 3))
        for i in range(n):
            for a in range(3):
                sig[i, a] = sigma0[i, a] - beta * (w_new[i, a] - w_old[i, a]) / h
                kap[i, a] = kappa0[i, a] - beta * (kappa_new[i, a] - kappa_old[i, a]) / h
    w = np.empty((n, 3))
    N = np.empty((n, 3))
    force = np.empty((n + 1, 3))
    torque = np.empty((n, 3))
    if not internal_loads(rod_data, kap, sig, tip_moment, xm, qm, w, N, force, torque):
        return False
    for j in range(1, n + 1):
        i = j - 1
        for a in range(3):
            dx = u[i, 3 + a]
            inertial = mass[j] * (2.0 * (dx - h * v[j, a]) / (h * h) + alpha_m * dx / h)
            out[i, 3 + a] = inertial - force[j, a] - node_forces[j, a]
    pi_new = np.empty(3)
    pi_old = np.empty(3)
    for i in range(first):
        for a in range(3):
            out[i, a] = u[i, a] * inertia[i, a] / (h * h)
    for i in range(first, n):
        e_old = e_mid = 1.0
        e_new = e_end[i]
        if dil:
            e_old = np.sqrt(w_old[i, 0] ** 2 + w_old[i, 1] ** 2 + w_old[i, 2] ** 2)
            e_mid = np.sqrt(w[i, 0] ** 2 + w[i, 1] ** 2 + w[i, 2] ** 2)
        for a in range(3):
            pi_new[a] = inertia[i, a] * (2.0 * u[i, a] / h - om[i, a]) / e_new
            pi_old[a] = inertia[i, a] * om[i, a] / e_old
        rp = rps[i]
        for a in range(3):
            fwd = rp[a, 0] * pi_new[0] + rp[a, 1] * pi_new[1] + rp[a, 2] * pi_new[2]
            back = rp[0, a] * pi_old[0] + rp[1, a] * pi_old[1] + rp[2, a] * pi_old[2]
            damp = alpha_m * inertia[i, a] * u[i, a] / (h * e_mid)
            out[i, a] = (fwd - back) / h + damp - torque[i, a]
    return True


@njit(cache=True)
def galpha_kinematics(model, state, h, u, coef, x_new, v_new, Q_new, om_new, aux_new,
                      aux_rot_new, acc_new, alpha_new):
    """The end of a generalised-alpha step with unknowns ``u`` (n, 6) = ``h Delta q``.

    Arnold and Bruls' form on the Lie group (Bruls and Cardona 2010), per node and element:
    ``q' = q exp(h Delta q)`` (``x + dx``, ``exp(-[theta])Q``), ``Delta q = v + h (1/2 - beta) a
    + h beta a'``, ``v' = v + h (1 - gamma) a + h gamma a'`` and ``(1 - alpha_m) a' + alpha_m a
    = (1 - alpha_f) vdot' + alpha_f vdot``, with ``a`` the scheme's auxiliary acceleration and
    ``vdot`` the true one; velocities and accelerations are material-frame vectors for the
    elements (the Lie algebra), added as they are. ``coef = (scheme, alpha_m, alpha_f, beta,
    gamma)``; ``state`` as in :func:`step_residual`."""
    x, v, Q, om, _, _, aux, aux_rot, acc, alpha = state
    am, af, beta, gamma = coef[1], coef[2], coef[3], coef[4]
    n = Q.shape[0]
    first = 0 if model[0][5] else 1
    for a in range(3):
        x_new[0, a] = x[0, a]
    v_new[0] = 0.0
    aux_new[0] = 0.0
    acc_new[0] = 0.0
    for j in range(1, n + 1):
        for a in range(3):
            du = u[j - 1, 3 + a]
            nxt = (du / h - v[j, a] - (0.5 - beta) * h * aux[j, a]) / (beta * h)
            x_new[j, a] = x[j, a] + du
            v_new[j, a] = v[j, a] + h * ((1.0 - gamma) * aux[j, a] + gamma * nxt)
            aux_new[j, a] = nxt
            acc_new[j, a] = ((1.0 - am) * nxt + am * aux[j, a] - af * acc[j, a]) / (1.0 - af)
    for i in range(n):
        if i < first:
            _copy(Q[i], Q_new[i])
            om_new[i] = 0.0
            aux_rot_new[i] = 0.0
            alpha_new[i] = 0.0
            continue
        _rotate(Q[i], u[i, 0:3], 1.0, Q_new[i])
        for a in range(3):
            nxt = (u[i, a] / h - om[i, a] - (0.5 - beta) * h * aux_rot[i, a]) / (beta * h)
            om_new[i, a] = om[i, a] + h * ((1.0 - gamma) * aux_rot[i, a] + gamma * nxt)
            aux_rot_new[i, a] = nxt
            alpha_new[i, a] = (
                (1.0 - am) * nxt + am * aux_rot[i, a] - af * alpha[i, a]
            ) / (1.0 - af)


@njit(cache=True)
def galpha_residual(model, loads, state, h, u, coef, out):
    """Residual of a generalised-alpha step (N per node, N m per element): the equations of
    motion at the step's end, ``m (vdot' - A(q', v'))`` and ``J (omdot' - A_rot(q', v'))``
    with ``A`` the accelerations of :func:`accelerations` (mass-proportional damping
    included). False when the stretch law has no solution at the end."""
    inertia = model[2]
    mass = model[1]
    n = u.shape[0]
    first = 0 if model[0][5] else 1
    x_new = np.empty((n + 1, 3))
    v_new = np.empty((n + 1, 3))
    aux_new = np.empty((n + 1, 3))
    acc_new = np.empty((n + 1, 3))
    Q_new = np.empty((n, 3, 3))
    om_new = np.empty((n, 3))
    aux_rot_new = np.empty((n, 3))
    alpha_new = np.empty((n, 3))
    galpha_kinematics(model, state, h, u, coef, x_new, v_new, Q_new, om_new, aux_new,
                      aux_rot_new, acc_new, alpha_new)
    acc_c = np.empty((n + 1, 3))
    alpha_c = np.empty((n, 3))
    if not accelerations(model, loads, x_new, v_new, Q_new, om_new, acc_c, alpha_c):
        return False
    for j in range(1, n + 1):
        for a in range(3):
            out[j - 1, 3 + a] = mass[j] * (acc_new[j, a] - acc_c[j, a])
    for i in range(n):
        for a in range(3):
            if i < first:
                out[i, a] = u[i, a] * inertia[i, a] / (h * h)
            else:
                out[i, a] = inertia[i, a] * (alpha_new[i, a] - alpha_c[i, a])
    return True


@njit(cache=True)
def step_residual(model, loads, state, h, u, coef, out):
    """Residual of one implicit step of the scheme ``coef[0]`` (:data:`MIDPOINT` or
    :data:`GENERALIZED_ALPHA`). ``state = (x, v, Q, om, w, kappa, aux, aux_rot, acc, alpha)``
    at the step's start: the strains, and the generalised-alpha's auxiliary and true
    accelerations (ignored by the midpoint rule)."""
    if coef[0] == MIDPOINT:
        x, v, Q, om, w, kappa = state[0], state[1], state[2], state[3], state[4], state[5]
        return midpoint_residual(model, loads, (x, v, Q, om, w, kappa), h, u, out)
    return galpha_residual(model, loads, state, h, u, coef, out)


@njit(cache=True)
def _lu6(a, piv):
    """In-place LU with partial pivoting of a square block; False if singular."""
    m = a.shape[0]
    scale = 0.0
    for i in range(m):
        for j in range(m):
            scale = max(scale, abs(a[i, j]))
    tiny = 1e-300 + 1e-15 * scale
    for k in range(m):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, m):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                p = i
        if not big > tiny:
            return False
        piv[k] = p
        if p != k:
            for j in range(m):
                a[k, j], a[p, j] = a[p, j], a[k, j]
        for i in range(k + 1, m):
            a[i, k] /= a[k, k]
            f = a[i, k]
            if f != 0.0:
                for j in range(k + 1, m):
                    a[i, j] -= f * a[k, j]
    return True


@njit(cache=True)
def _lu6_inverse(lu, piv, out):
    """The inverse of the block factorised by :func:`_lu6`, into ``out``: the substitutions for
    all columns of the identity at once, each column's operations in the order of a solve."""
    m = lu.shape[0]
    out[:] = 0.0
    for c in range(m):
        out[c, c] = 1.0
    for k in range(m):
        p = piv[k]
        if p != k:
            for c in range(m):
                out[k, c], out[p, c] = out[p, c], out[k, c]
    for i in range(1, m):
        for k in range(i):
            f = lu[i, k]
            for c in range(m):
                out[i, c] -= f * out[k, c]
    for i in range(m - 1, -1, -1):
        for k in range(i + 1, m):
            f = lu[i, k]
            for c in range(m):
                out[i, c] -= f * out[k, c]
        d = lu[i, i]
        for c in range(m):
            out[i, c] /= d


@njit(cache=True)
def _product(a, b, out, subtract):
    """``out = a b`` (or ``out -= a b`` with ``subtract``) for :data:`BLOCK` square blocks."""
    for i in range(BLOCK):
        # the row's six sums side by side in registers, each over k in order: the result of
        # six dot products to the bit, without their chains of dependent additions
        s0 = s1 = s2 = s3 = s4 = s5 = 0.0
        for k in range(BLOCK):
            f = a[i, k]
            s0 += f * b[k, 0]
            s1 += f * b[k, 1]
            s2 += f * b[k, 2]
            s3 += f * b[k, 3]
            s4 += f * b[k, 4]
            s5 += f * b[k, 5]
        row = (s0, s1, s2, s3, s4, s5)
        for j in range(BLOCK):
            out[i, j] = out[i, j] - row[j] if subtract else row[j]


@njit(cache=True)
def block_factor(lower, lower2, diag, upper, inverse, piv, gain, gain2):
    """Block LU of a matrix with block rows ``(lower2[r], lower[r], diag[r], upper[r])`` on
    the columns ``r-2 .. r+1`` (blocks :data:`BLOCK` x :data:`BLOCK`; a second lower band:
    the ``pyelastica`` law's joint couples see the node two elements back through the
    Voronoi dilatation).

    ``inverse[r]`` the inverse of the pivot block ``P[r] = diag[r] - gain[r] upper[r-1]``
    (from its LU with partial pivoting; ``piv`` is scratch), ``gain2[r] = lower2[r]
    P[r-2]^-1`` and ``gain[r] = (lower[r] - gain2[r] upper[r-2]) P[r-1]^-1``, so that a solve
    is products only. False if a pivot block is singular."""
    nb = diag.shape[0]
    m = diag.shape[1]
    pivot = np.empty((m, m))
    left = np.empty((m, m))
    for r in range(nb):
        _copy(diag[r], pivot)
        if r > 0:
            _product(gain[r], upper[r - 1], pivot, True)
        if not _lu6(pivot, piv[r]):
            return False
        _lu6_inverse(pivot, piv[r], inverse[r])
        if r + 1 < nb:
            _copy(lower[r + 1], left)
            if r > 0:
                _product(lower2[r + 1], inverse[r - 1], gain2[r + 1], False)
                _product(gain2[r + 1], upper[r - 1], left, True)
            _product(left, inverse[r], gain[r + 1], False)
    return True


@njit(cache=True, inline="always")
def _minus_product(s, block, vector):
    """``s - block @ vector`` for a 6-tuple ``s``, a 6 x 6 ``block`` and a 6-vector: six
    independent sums in registers (a row-by-row dot product would be one chain of dependent
    additions, several times slower)."""
    s0, s1, s2, s3, s4, s5 = s
    for k in range(BLOCK):
        b = vector[k]
        s0 -= block[0, k] * b
        s1 -= block[1, k] * b
        s2 -= block[2, k] * b
        s3 -= block[3, k] * b
        s4 -= block[4, k] * b
        s5 -= block[5, k] * b
    return s0, s1, s2, s3, s4, s5


@njit(cache=True)
def block_solve(inverse, gain, gain2, upper, rhs, out):
    """Solve the system factorised by :func:`block_factor` (blocks of :data:`BLOCK`) for
    ``rhs`` (nb, 6) into ``out`` (``rhs`` is overwritten by the forward sweep)."""
    nb = rhs.shape[0]
    zero = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for r in range(1, nb):
        s = (rhs[r, 0], rhs[r, 1], rhs[r, 2], rhs[r, 3], rhs[r, 4], rhs[r, 5])
        s = _minus_product(s, gain[r], rhs[r - 1])
        if r > 1:
            s = _minus_product(s, gain2[r], rhs[r - 2])
        for a in range(BLOCK):
            rhs[r, a] = s[a]
    for r in range(nb - 1, -1, -1):
        y = (rhs[r, 0], rhs[r, 1], rhs[r, 2], rhs[r, 3], rhs[r, 4], rhs[r, 5])
        if r + 1 < nb:
            y = _minus_product(y, upper[r], out[r + 1])
        s = _minus_product(zero, inverse[r], y)
        for a in range(BLOCK):
            out[r, a] = -s[a]


@njit(cache=True)
def step_jacobian(model, loads, state, h, u, coef, res, lower, lower2, diag, upper):
    """Jacobian (6 x 6 blocks) of :func:`step_residual` at ``u`` by coloured forward
    differences: block-tridiagonal (3 colours), and for the ``pyelastica`` law a second lower
    band ``lower2`` (4 colours: its joint couples see the node two elements back through the
    Voronoi dilatation). False when a perturbed residual has no solution."""
    rod_data = model[0]
    n = u.shape[0]
    colours = 4 if rod_data[6] else 3
    step_x = FD_STEP * rod_data[0].min()
    up = u.copy()
    rp = np.empty_like(res)
    lower[:] = 0.0
    lower2[:] = 0.0
    diag[:] = 0.0
    upper[:] = 0.0
    for colour in range(colours):
        for k in range(BLOCK):
            step = FD_STEP if k < 3 else step_x
            _copy(u, up)
            for c in range(colour, n, colours):
                up[c, k] += step
            if not step_residual(model, loads, state, h, up, coef, rp):
                return False
            for c in range(colour, n, colours):
                for a in range(BLOCK):
                    diag[c, a, k] = (rp[c, a] - res[c, a]) / step
                    if c > 0:
                        upper[c - 1, a, k] = (rp[c - 1, a] - res[c - 1, a]) / step
                    if c < n - 1:
                        lower[c + 1, a, k] = (rp[c + 1, a] - res[c + 1, a]) / step
                    if colours == 4 and c < n - 2:
                        lower2[c + 2, a, k] = (rp[c + 2, a] - res[c + 2, a]) / step
    return True


@njit(cache=True)
def _increment_size(delta, rest_lengths):
    """Largest change of a node position or an element rotation times its length, m."""
    size = 0.0
    for i in range(delta.shape[0]):
        rot = np.sqrt(delta[i, 0] ** 2 + delta[i, 1] ** 2 + delta[i, 2] ** 2) * rest_lengths[i]
        dis = np.sqrt(delta[i, 3] ** 2 + delta[i, 4] ** 2 + delta[i, 5] ** 2)
        size = max(size, rot, dis)
    return size


@njit(cache=True)
def _inertia_diagonal(model, h, coef, out):
    """The step-size part of the tangent's diagonal blocks, into ``out`` (n, 6): per node
    ``m (2/h^2 + alpha/h)`` (midpoint) or ``m ((1 - alpha_m) / ((1 - alpha_f) beta h^2) +
    alpha gamma / (beta h))`` (generalised-alpha), per element the same with ``J``."""
    mass, inertia, alpha_m = model[1], model[2], model[3]
    n = out.shape[0]
    if coef[0] == MIDPOINT:
        scale = 2.0 / (h * h) + alpha_m / h
    else:
        am, af, beta, gamma = coef[1], coef[2], coef[3], coef[4]
        scale = (1.0 - am) / ((1.0 - af) * beta * h * h) + alpha_m * gamma / (beta * h)
    for i in range(n):
        for a in range(3):
            out[i, a] = inertia[i, a] * scale
            out[i, 3 + a] = mass[i + 1] * scale


@njit(cache=True)
def _rescale(model, factors, h_from, h_to, coef):
    """Move the stored tangent from step ``h_from`` to ``h_to`` (its inertia part) and factor it.

    The rest of the tangent (stiffness, and the gyroscopic and damping terms, which change
    with the step too but little) is kept: the chord Newton iteration only needs a tangent
    close enough to contract. False if a pivot block is singular."""
    lower, lower2, diag, upper, inverse, piv, gain, gain2 = factors
    n = diag.shape[0]
    before = np.empty((n, BLOCK))
    after = np.empty((n, BLOCK))
    _inertia_diagonal(model, h_from, coef, before)
    _inertia_diagonal(model, h_to, coef, after)
    for i in range(n):
        for a in range(BLOCK):
            diag[i, a, a] += after[i, a] - before[i, a]
    return block_factor(lower, lower2, diag, upper, inverse, piv, gain, gain2)


@njit(cache=True)
def step_newton(model, loads, state, h, u, coef, factors, h_factors, tolerance, max_iterations):
    """Solve one implicit step for ``u`` (updated in place, starting from the guess).

    ``factors = (lower, lower2, diag, upper, inverse, piv, gain, gain2)`` hold a tangent built
    for the step ``h_factors`` (NaN: none) and its factorisation (:func:`block_factor`). It is
    reused (chord Newton) for the same step, moved to a new step by its inertia part
    otherwise, and rebuilt by finite differences at the current iterate when there is none
    or the iteration contracts slowly. Converged when the largest change of a node position
    or of an element rotation times its length is below ``tolerance`` (m), or when the
    observed contraction puts the iterate within a tenth of it. Returns ``(status,
    iterations, jacobians, h_factors)``.
    """
    lower, lower2, diag, upper, inverse, piv, gain, gain2 = factors
    rest_lengths = model[0][0]
    n = u.shape[0]
    res = np.empty((n, BLOCK))
    delta = np.empty((n, BLOCK))
    jacobians = 0
    need = not h_factors == h_factors  # NaN: no tangent yet
    if not need and h_factors != h:
        if not _rescale(model, factors, h_factors, h, coef):
            need = True
        h_factors = h
    previous = np.inf
    for it in range(max_iterations):
        if not step_residual(model, loads, state, h, u, coef, res):
            return STEP_NO_STRETCH, it, jacobians, np.nan
        if not np.all(np.isfinite(res)):
            return STEP_NO_CONVERGENCE, it, jacobians, np.nan
        if need:
            if not step_jacobian(model, loads, state, h, u, coef, res, lower, lower2, diag,
                                 upper):
                return STEP_NO_STRETCH, it, jacobians, np.nan
            if not block_factor(lower, lower2, diag, upper, inverse, piv, gain, gain2):
                return STEP_SINGULAR, it, jacobians, np.nan
            jacobians += 1
            h_factors = h
            need = False
            previous = np.inf
        for i in range(n):
            for a in range(BLOCK):
                res[i, a] = -res[i, a]
        block_solve(inverse, gain, gain2, upper, res, delta)
        for i in range(n):
            for a in range(BLOCK):
                u[i, a] += delta[i, a]
        size = _increment_size(delta, rest_lengths)
        # the iterate's distance from the solution: rate / (1 - rate) times the last
        # correction for a contraction at the observed rate (Hairer and Wanner, IV.8); held
        # to a tenth of the tolerance, as far as a last correction below it leaves the iterate
        rate = size / previous  # 0 at the first iteration (previous: inf): not known yet
        if size <= tolerance or (
            0.0 < rate < 0.5 and rate * size <= 0.1 * (1.0 - rate) * tolerance
        ):
            return STEP_OK, it + 1, jacobians, h_factors
        if size > 0.3 * previous and jacobians == 0:
            need = True  # a stale tangent contracts too slowly: rebuild it
        elif size > previous:
            return STEP_NO_CONVERGENCE, it + 1, jacobians, h_factors
        previous = size
    return STEP_NO_CONVERGENCE, max_iterations, jacobians, h_factors


@njit(cache=True)
def advance(model, state, h, u, x_new, v_new, Q_new, om_new):
    """The state at the end of a solved midpoint step."""
    x, v, Q, om = state[0], state[1], state[2], state[3]
    n = Q.shape[0]
    first = 0 if model[0][5] else 1
    for a in range(3):
        x_new[0, a] = x[0, a]
    v_new[0] = 0.0
    for j in range(1, n + 1):
        for a in range(3):
            x_new[j, a] = x[j, a] + u[j - 1, 3 + a]
            v_new[j, a] = 2.0 * u[j - 1, 3 + a] / h - v[j, a]
    for i in range(n):
        if i < first:
            _copy(Q[i], Q_new[i])
            om_new[i] = 0.0
        else:
            _rotate(Q[i], u[i, 0:3], 1.0, Q_new[i])
            for a in range(3):
                om_new[i, a] = 2.0 * u[i, a] / h - om[i, a]


@njit(cache=True)
def step_dissipation(model, state, h, u, w_new, kappa_new):
    """Energy the Rayleigh damping takes out over a midpoint step, J: the damping forces and
    stresses at the midpoint times the step's displacements, rotations and strain changes."""
    rod_data, mass, inertia, alpha_m, beta, dil = model
    rest_lengths, shear_stretch, bend_twist, joint_lengths, _, clamp_joint, _ = rod_data
    w_old, kappa_old = state[4], state[5]
    n = u.shape[0]
    first = 0 if clamp_joint else 1
    energy = 0.0
    if alpha_m > 0.0:
        for j in range(1, n + 1):
            for a in range(3):
                energy += alpha_m * mass[j] * u[j - 1, 3 + a] ** 2 / h
        for i in range(first, n):
            e = 1.0
            if dil:
                e = 0.5 * (
                    np.sqrt(w_old[i, 0] ** 2 + w_old[i, 1] ** 2 + w_old[i, 2] ** 2)
                    + np.sqrt(w_new[i, 0] ** 2 + w_new[i, 1] ** 2 + w_new[i, 2] ** 2)
                )
            for a in range(3):
                energy += alpha_m * inertia[i, a] * u[i, a] ** 2 / (h * e)
    if beta > 0.0:
        for i in range(n):
            for a in range(3):
                dw = w_new[i, a] - w_old[i, a]
                energy += beta * rest_lengths[i] * shear_stretch[i, a] * dw * dw / h
        for j in range(first, n):
            for a in range(3):
                dk = kappa_new[j, a] - kappa_old[j, a]
                energy += beta * joint_lengths[j] * bend_twist[j, a] * dk * dk / h
    return energy


@njit(cache=True)
def verlet_run(model, basis, times, values, nu, x, v, Q, om, t0, dt, steps, every, rec):
    """PyElastica's position Verlet with its analytical linear damper, ``steps`` steps of
    ``dt`` from ``t0``, updating the state in place.

    Per step: half drift (``x += dt/2 v``, ``Q = exp(-[dt/2 om])Q``), accelerations at
    ``t + dt/2`` (mass-proportional Rayleigh damping explicit in them), kick, the damper's
    exact decay ``exp(-nu dt)`` of ``v`` and ``om``, half drift. After every ``every`` steps
    the time, node positions and energies go into ``rec = (time (m,), positions (m, n+1, 3),
    kinetic (m,), potential (m,), dissipated (m,))`` from row 1 on; ``rec_d[0]`` holds the
    dissipation before the first step. Returns False when the motion diverged (the tip
    :data:`DIVERGED` rod lengths from the clamp, or the stretch law without solution).
    """
    rod_data, mass, inertia, alpha_m, _, dil = model
    rest_lengths = rod_data[0]
    rec_t, rec_x, rec_k, rec_p, rec_d = rec
    n = Q.shape[0]
    first = 0 if rod_data[5] else 1
    acc = np.empty((n + 1, 3))
    alpha = np.empty((n, 3))
    q = np.empty((3, 3))
    decay = np.exp(-nu * dt)
    reach = DIVERGED * rest_lengths.sum()
    dissipated = rec_d[0]
    row = 1
    for s in range(steps):
        t = t0 + s * dt
        for j in range(1, n + 1):
            for a in range(3):
                x[j, a] += 0.5 * dt * v[j, a]
        for i in range(first, n):
            _copy(Q[i], q)
            _rotate(q, om[i], 0.5 * dt, Q[i])
        loads = loads_from_parameters(basis, parameters_at(times, values, t + 0.5 * dt))
        if not accelerations(model, loads, x, v, Q, om, acc, alpha):
            return False
        for j in range(1, n + 1):
            for a in range(3):
                dissipated += alpha_m * mass[j] * v[j, a] ** 2 * dt
                v[j, a] += dt * acc[j, a]
                dissipated += 0.5 * mass[j] * v[j, a] ** 2 * (1.0 - decay * decay)
                v[j, a] *= decay
        for i in range(first, n):
            e = 1.0
            if dil:
                e = np.sqrt(((x[i + 1] - x[i]) ** 2).sum()) / rest_lengths[i]
            for a in range(3):
                dissipated += alpha_m * inertia[i, a] * om[i, a] ** 2 * dt / e
                om[i, a] += dt * alpha[i, a]
                dissipated += 0.5 * inertia[i, a] * om[i, a] ** 2 * (1.0 - decay * decay) / e
                om[i, a] *= decay
        for j in range(1, n + 1):
            for a in range(3):
                x[j, a] += 0.5 * dt * v[j, a]
        for i in range(first, n):
            _copy(Q[i], q)
            _rotate(q, om[i], 0.5 * dt, Q[i])
        if not np.sqrt(((x[n] - x[0]) ** 2).sum()) <= reach:
            return False
        if (s + 1) % every == 0 and row < rec_t.shape[0]:
            t = t0 + (s + 1) * dt
            end = loads_from_parameters(basis, parameters_at(times, values, t))
            rec_t[row] = t
            _copy(x, rec_x[row])
            rec_k[row] = kinetic_energy(model, x, v, Q, om)
            rec_p[row] = strain_energy(rod_data, end[2], end[3], x, Q) + load_potential(
                end[0], x
            )
            rec_d[row] = dissipated
            row += 1
    rec_d[0] = dissipated
    return True


# outcomes of implicit_run
RUN_DONE = 0
RUN_FULL = 1
RUN_MIN_STEP_NEWTON = 2
RUN_MIN_STEP_ERROR = 3
RUN_NO_STRETCH = 4


@njit(cache=True)
def _record(model, basis, times, values, t, x, Q, kinetic, dissipated, h, rec, row):
    rec_t, rec_x, rec_k, rec_p, rec_d, rec_h = rec
    end = loads_from_parameters(basis, parameters_at(times, values, t))
    rec_t[row] = t
    _copy(x, rec_x[row])
    rec_k[row] = kinetic
    rec_p[row] = strain_energy(model[0], end[2], end[3], x, Q) + load_potential(end[0], x)
    rec_d[row] = dissipated
    rec_h[row] = h


@njit(cache=True)
def _damping_power(model, v, om, w):
    """Power of the mass-proportional damping, ``alpha (sum m v.v + sum om.J om / e^p)``, W."""
    _, mass, inertia, alpha_m, _, dil = model
    n = om.shape[0]
    power = 0.0
    for j in range(n + 1):
        power += mass[j] * (v[j, 0] ** 2 + v[j, 1] ** 2 + v[j, 2] ** 2)
    for i in range(n):
        e = np.sqrt(w[i, 0] ** 2 + w[i, 1] ** 2 + w[i, 2] ** 2) if dil else 1.0
        for a in range(3):
            power += inertia[i, a] * om[i, a] ** 2 / e
    return alpha_m * power


@njit(cache=True)
def implicit_run(model, basis, history, breaks, jumps, nu, coef, x, v, Q, om, accs, factors,
                 control, counts, settings, rec):
    """The adaptive implicit run (midpoint or generalised-alpha, ``coef`` as in
    :func:`step_residual`), from ``control[0]`` to ``settings[7]``, updating the state
    ``(x, v, Q, om)`` in place.

    ``history = (times, values)`` of the loads; ``breaks`` the times to land on (ascending,
    the end last) and ``jumps`` whether the loads jump there (the accelerations are then
    re-evaluated, and the generalised-alpha restarted); ``nu`` PyElastica's analytical
    damper, applied as exact half-step decays around each step. ``accs = (acc, alpha, aux,
    aux_rot)``: the last accelerations (midpoint: the last step's mean; generalised-alpha:
    the true ones at the step's start) and the generalised-alpha's auxiliary accelerations.
    Newton starts from the predictor ``u = h v + h^2/2 a``; its distance from the converged
    step, ``c h^3 j``, measures the scheme's error ``e h^3 j`` (Milne's device; midpoint
    ``c = (1 + r) / 4`` with ``r h / 2`` the lag of its mean acceleration and ``e = 1/12``,
    generalised-alpha ``c = beta + (alpha_m - alpha_f) / 2`` and ``e = c - 1/6``). It also
    sees a residual static error that a step much longer than the slowest period would
    reflect about the equilibrium without moving.
    ``control = [t, h, spacing, dissipated, factor_step, kinetic]`` and ``counts = [steps,
    rejected, iterations, jacobians, row, next_break]`` carry the run between calls (with
    the state, ``accs`` and ``factors``: all that the next step depends on; the strains are
    recomputed from ``x``, ``Q``, as the steps compute them);
    ``settings = (tolerance m, newton tolerance m, max Newton iterations, max_step,
    min_step, adaptive, record_every, t_end)``; ``rec`` as in :func:`_record`. Returns
    :data:`RUN_DONE`, :data:`RUN_FULL` (the buffers are full: call again with fresh ones and
    ``counts[4] = 0``) or a failure code.
    """
    tol, newton_tol, max_it, max_step, min_step, adaptive, every, t_end = settings
    times, values = history
    acc_prev, alpha_prev, aux, aux_rot = accs
    midpoint = coef[0] == MIDPOINT
    c_alpha = coef[3] + 0.5 * (coef[1] - coef[2])
    rod_data = model[0]
    lengths = rod_data[0]
    n = Q.shape[0]
    t, h, spacing = control[0], control[1], control[2]
    # the kinetic energy is carried, not recomputed: after a damper's decay the steps take it
    # as decay^2 times that of the undecayed rates, which differs from it in the last bits
    dissipated, factor_step, kinetic = control[3], control[4], control[5]
    w = np.empty((n, 3))
    kappa = np.empty((n, 3))
    strains(rod_data, x, Q, w, kappa)
    u = np.empty((n, BLOCK))
    guess = np.empty((n, BLOCK))
    x_new, v_new = np.empty_like(x), np.empty_like(v)
    Q_new, om_new = np.empty_like(Q), np.empty_like(om)
    v_half, om_half = np.empty_like(v), np.empty_like(om)
    w_new, kappa_new = np.empty_like(w), np.empty_like(kappa)
    acc, alpha = np.empty_like(x), np.empty_like(om)
    aux_new, aux_rot_new = np.empty_like(x), np.empty_like(om)
    status = RUN_DONE
    while t < t_end:
        if counts[4] >= rec[0].shape[0]:
            status = RUN_FULL
            break
        target = breaks[counts[5]]
        h_try = min(h, max_step, target - t)
        if target - t - h_try < 1e-9 * h_try:
            h_try = target - t
        clipped = h_try < h
        decay = np.exp(-0.5 * nu * h_try)
        for j in range(n + 1):
            for a in range(3):
                v_half[j, a] = v[j, a] * decay
        for i in range(n):
            for a in range(3):
                om_half[i, a] = om[i, a] * decay
        # the damper's decay takes (1 - decay^2) of the kinetic energy, a quadratic form
        loss = (1.0 - decay * decay) * kinetic
        state = (x, v_half, Q, om_half, w, kappa, aux, aux_rot, acc_prev, alpha_prev)
        for i in range(n):
            for a in range(3):
                u[i, a] = h_try * om_half[i, a] + 0.5 * h_try * h_try * alpha_prev[i, a]
                u[i, 3 + a] = h_try * v_half[i + 1, a] + 0.5 * h_try * h_try * acc_prev[i + 1, a]
        _copy(u, guess)
        # the midpoint rule takes the loads at the step's middle, generalised-alpha at its end
        t_loads = t + 0.5 * h_try if midpoint else t + h_try
        loads = loads_from_parameters(basis, parameters_at(times, values, t_loads))
        code, its, built, factor_step = step_newton(
            model, loads, state, h_try, u, coef, factors, factor_step, newton_tol, max_it
        )
        counts[2] += its
        counts[3] += built
        if code != STEP_OK:
            counts[1] += 1
            factor_step = np.nan
            h = 0.5 * h_try
            if h < min_step:
                status = RUN_MIN_STEP_NEWTON
                break
            continue
        if midpoint:
            advance(model, state, h_try, u, x_new, v_new, Q_new, om_new)
            for j in range(1, n + 1):
                for a in range(3):
                    acc[j, a] = (v_new[j, a] - v_half[j, a]) / h_try
            acc[0] = 0.0
            for i in range(n):
                for a in range(3):
                    alpha[i, a] = (om_new[i, a] - om_half[i, a]) / h_try
        else:
            galpha_kinematics(model, state, h_try, u, coef, x_new, v_new, Q_new, om_new,
                              aux_new, aux_rot_new, acc, alpha)
        change = 0.0
        for i in range(n):
            rot = 0.0
            dis = 0.0
            for a in range(3):
                rot += (u[i, a] - guess[i, a]) ** 2
                dis += (u[i, 3 + a] - guess[i, 3 + a]) ** 2
            change = max(change, np.sqrt(rot) * lengths[i], np.sqrt(dis))
        if midpoint:
            error = change / (3.0 * (1.0 + 2.0 * spacing / h_try)) / tol
        else:
            error = change * (c_alpha - 1.0 / 6.0) / c_alpha / tol
        if adaptive and error > 1.0:
            counts[1] += 1
            h = h_try * max(0.2, 0.9 * error ** (-1.0 / 3.0))
            if h < min_step:
                status = RUN_MIN_STEP_ERROR
                break
            continue
        strains(rod_data, x_new, Q_new, w_new, kappa_new)
        if midpoint:
            dissipated += step_dissipation(model, state, h_try, u, w_new, kappa_new)
        elif model[3] > 0.0:
            dissipated += 0.5 * h_try * (_damping_power(model, v_half, om_half, w)
                                         + _damping_power(model, v_new, om_new, w_new))
        dissipated += loss
        _copy(x_new, x)
        for i in range(n):
            _copy(Q_new[i], Q[i])
        for j in range(n + 1):
            for a in range(3):
                v[j, a] = v_new[j, a] * decay
        for i in range(n):
            for a in range(3):
                om[i, a] = om_new[i, a] * decay
        kinetic = kinetic_energy(model, x, v_new, Q, om_new)
        dissipated += (1.0 - decay * decay) * kinetic
        kinetic *= decay * decay
        _copy(w_new, w)
        _copy(kappa_new, kappa)
        landed = h_try == target - t
        t = target if landed else t + h_try
        counts[0] += 1
        _copy(acc, acc_prev)
        _copy(alpha, alpha_prev)
        if not midpoint:
            _copy(aux_new, aux)
            _copy(aux_rot_new, aux_rot)
        # the midpoint's mean acceleration lags half a step behind the next step's start
        spacing = 0.5 * h_try if midpoint else 0.0
        if landed:
            if jumps[counts[5]]:
                end = loads_from_parameters(basis, parameters_at(times, values, t))
                if not accelerations(model, end, x, v, Q, om, acc_prev, alpha_prev):
                    status = RUN_NO_STRETCH
                    break
                _copy(acc_prev, aux)
                _copy(alpha_prev, aux_rot)
                spacing = 0.0
            counts[5] += 1
        if adaptive:
            grow = 0.9 * error ** (-1.0 / 3.0) if error > 0.0 else 2.0
            if not clipped and (grow < 0.9 or grow > 1.5):
                h = h_try * min(2.0, max(0.2, grow))
            elif clipped and grow < 1.0:
                h = min(h, h_try * max(0.2, grow))
        if counts[0] % every == 0 or t >= t_end:
            _record(model, basis, times, values, t, x, Q, kinetic, dissipated, h_try, rec,
                    counts[4])
            counts[4] += 1
    control[0], control[1], control[2], control[3], control[4], control[5] = (
        t, h, spacing, dissipated, factor_step, kinetic
    )
    return status
