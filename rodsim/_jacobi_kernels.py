"""Compiled conjugate-point test of a shooting solution: its stability from the Jacobi
equations, one more RK4 pass over the same steps.

With dead loads the internal force is known and the positions follow the rotations, so the
second variation of the energy is a quadratic form in the rotation field ``dtheta`` alone
(material frame, ``dR = R [dtheta]x``); its Jacobi equations are the variational equations of
the shooting pass (:func:`rodsim._shooting_kernels._rhs_variational`) in ``(dtheta, dm)``, with
``dm`` the change of the lab moment. A clamped-free rod is stable when every piece ``[sigma, L]``
of it, clamped at ``sigma`` and free at the tip, is (Manning, SIAM Review 51 (2009) 193-212;
Dhanakoti, arXiv 2407.07601): a short piece at the tip is, and stability is lost at the first
``sigma`` where that piece has a Jacobi field with ``dtheta(sigma) = 0`` and a free tip,
``dm(L) = 0`` -- a conjugate point. With ``T(sigma)`` the ``dtheta`` of the three fields that
start at the tip with ``dtheta(L) = I``, ``dm(L) = 0``, the conjugate points are the zeros of
``det T`` on ``[0, L]``; each simple one adds an unstable mode (the Morse index theorem: the
Legendre condition holds, ``B^-1`` being positive definite), and ``det T`` changes sign there.

The fields are integrated from the clamp (six of them, ``dtheta(0) = e_i`` and ``dm(0) =
e_i``, 36 values with the 15 of the state), so they follow the solution's own RK4 steps; the
three tip-started ones are their combination with ``dtheta(L) = I``, ``dm(L) = 0``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rodsim._shooting_kernels import BASE, _det3, _rhs_variational, _step

#: The state and six Jacobi fields of (dtheta, dm).
JACOBI = BASE + 36


@njit(cache=True)
def jacobi_pass(x, grid, rod_c, loads, work, theta, tip_dm) -> bool:
    """One RK4 pass from the clamp with clamp moment ``x`` (lab, N m) carrying the six Jacobi
    fields (columns 0-2: ``dtheta(0) = e_i``; 3-5: ``dm(0) = e_i`` [1/(N m)]). ``theta`` (S+1,
    3, 6) gets their ``dtheta`` at the step nodes, ``tip_dm`` (3, 6) their ``dm(L)``; ``work``
    is six arrays of :data:`JACOBI` values. Returns False when a value is not finite."""
    base_position, R0 = rod_c[0], rod_c[1]
    y, yt, k1, k2, k3, k4 = work
    y[:] = 0.0
    for a in range(3):
        y[a] = base_position[a]
        y[12 + a] = x[a]
        for b in range(3):
            y[3 + 3 * a + b] = R0[a, b]
    for col in range(3):
        y[BASE + 6 * col + col] = 1.0
        y[BASE + 6 * (col + 3) + 3 + col] = 1.0
    for a in range(3):
        for col in range(6):
            theta[0, a, col] = y[BASE + 6 * col + a]
    for j in range(grid[0].shape[0]):
        h, c, n0, nh, n1 = _step(j, grid, rod_c, loads)
        _rhs_variational(y, n0, c, k1)
        for a in range(JACOBI):
            yt[a] = y[a] + 0.5 * h * k1[a]
        _rhs_variational(yt, nh, c, k2)
        for a in range(JACOBI):
            yt[a] = y[a] + 0.5 * h * k2[a]
        _rhs_variational(yt, nh, c, k3)
        for a in range(JACOBI):
            yt[a] = y[a] + h * k3[a]
        _rhs_variational(yt, n1, c, k4)
        sixth = h / 6.0
        for a in range(JACOBI):
            y[a] += sixth * (k1[a] + 2.0 * (k2[a] + k3[a]) + k4[a])
        for a in range(3):
            for col in range(6):
                theta[j + 1, a, col] = y[BASE + 6 * col + a]
    finite = True
    for a in range(3):
        for col in range(6):
            tip_dm[a, col] = y[BASE + 6 * col + 3 + a]
            finite = finite and np.isfinite(tip_dm[a, col])
    return finite


@njit(cache=True)
def conjugate_test(theta, tip_dm):
    """``(crossings, margin, largest_change)`` from the fields of :func:`jacobi_pass`.

    ``crossings``: sign changes of ``det T(sigma)`` from the tip to the clamp over the step
    nodes (each simple conjugate point is one; a double one, of a symmetric rod, is none: it
    shows as a margin near zero). ``margin``: the least ``det T`` over the nodes (1 at the tip;
    zero at a critical load, where the conjugate point reaches the clamp). ``largest_change``:
    the largest change of an entry of ``T`` from one node to the next (the nodes resolve ``T``
    only when it is well below 1).
    """
    S = theta.shape[0] - 1
    phi = np.empty((6, 6))
    for a in range(3):
        for col in range(6):
            phi[a, col] = theta[S, a, col]
            phi[3 + a, col] = tip_dm[a, col]
    start = np.zeros((6, 3))
    for a in range(3):
        start[a, a] = 1.0
    # the clamp values of the three fields with dtheta(L) = I, dm(L) = 0
    combination = np.linalg.solve(phi, start)
    T = np.empty((3, 3))
    previous = np.eye(3)
    last_sign = 1.0
    crossings = 0
    margin = np.inf
    largest_change = 0.0
    for j in range(S, -1, -1):
        for a in range(3):
            for b in range(3):
                acc = 0.0
                for col in range(6):
                    acc += theta[j, a, col] * combination[col, b]
                T[a, b] = acc
                largest_change = max(largest_change, abs(acc - previous[a, b]))
                previous[a, b] = acc
        d = _det3(T)
        if d != 0.0:
            sign = 1.0 if d > 0.0 else -1.0
            if sign != last_sign:
                crossings += 1
                last_sign = sign
        margin = min(margin, d)
    return crossings, margin, largest_change
