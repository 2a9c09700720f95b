"""The compiled tip sensitivities of many cases of the shooting solver (:mod:`rodsim.sensitivity`).

The method is :mod:`rodsim.sensitivity`'s for a shooting state, case after case in one call:
the clamp moment ``x`` of each case's shape polished by Newton on the tip moment's misfit
``r(x, p)``, ``dr/dx`` by central differences of RK4 passes, then for each parameter ``dr/dp_j``
from the passes of the models at ``p +- h_j e_j`` at fixed ``x``, ``dx = -(dr/dx)^-1 dr/dp_j``
and the tip of those models at ``x +- h_j dx`` (the dense output's arithmetic). A sweep's worth
of cases costs about ``4 k + 10`` passes each, with no Python between them: for the tips of a
calibration's data this is what makes the exact Jacobian cheaper than differences of sweeps.

The models are :func:`rodsim._shooting_kernels.pack`'s float arrays, one row per model (the
one at ``p``, then ``p + h_0``, ``p - h_0``, ``p + h_1``, ...), sharing one int array: the same
rod structure (modules, steps, nodes) at every ``p``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rodsim._shooting_kernels import (
    _det3,
    buffers,
    combine_loads,
    dense_output,
    moment_from_positions,
    shoot,
    tip_output,
    unpack,
)
from rodsim.kernels import _inverse3, plain

#: Case outcomes of :func:`tip_sensitivities`.
CASE_OK = 0
#: The case's shape is not the shooting equilibrium next to it (a discrete hand-off), or
#: Newton did not converge from its clamp moment: the caller linearises it otherwise.
CASE_NOT_SHOT = 1
#: ``dr/dx`` is singular (a conjugate point at the tip): no sensitivities.
CASE_SINGULAR = 2
#: Relative central-difference step in the clamp moment (of the torque scale): a pass is
#: smooth in it, so the truncation is ~1e-12, the round-off eps / 1e-6.
STATE_STEP = 1e-6


@njit(cache=True)
def _residual(x, grid, rod_c, loads, work, Y, out):
    """The tip moment's misfit of one pass from ``x`` into ``out``; False if not finite."""
    return shoot(x, plain(False), grid, rod_c, loads, work, Y, out, work[7])


@njit(cache=True)
def _polish(x, grid, rod_c, loads, work, Y, tolerance, max_iterations):
    """Newton on the misfit from ``x`` (in place) to ``tolerance`` (N m); True if there."""
    r = np.empty(3)
    J = work[7]
    Jinv = np.empty((3, 3))
    for _ in range(max_iterations):
        if not shoot(x, plain(True), grid, rod_c, loads, work, Y, r, J):
            return False
        if np.abs(r).max() <= tolerance:
            return True
        if _inverse3(J, Jinv) == 0.0:
            return False
        for a in range(3):
            x[a] -= Jinv[a, 0] * r[0] + Jinv[a, 1] * r[1] + Jinv[a, 2] * r[2]
    return False


@njit(cache=True)
def equilibrium(grid, rod_c, loads, lengths, node_s, mid_s, positions, tolerance,
                max_iterations, state_floor, gap_limit, work, Y, x, shape, directors, J):
    """The shooting equilibrium of a case's shape ``positions`` (n+1, 3) with its ``loads``:
    the clamp moment of that shape polished by Newton to ``tolerance`` (N m) into ``x``, its
    dense output into ``shape`` and ``directors``, and ``dr/dx`` by central differences of
    passes (step ``STATE_STEP`` of ``|x|`` plus ``state_floor``, N m) into ``J``. Returns
    :data:`CASE_OK`; :data:`CASE_NOT_SHOT` where Newton fails or the shape is further than
    ``gap_limit`` (m) from the equilibrium's (a discrete hand-off); :data:`CASE_SINGULAR`
    where ``J`` is singular."""
    moment_from_positions(positions, node_s, loads, lengths, x)
    if not _polish(x, grid, rod_c, loads, work, Y, tolerance, max_iterations):
        return CASE_NOT_SHOT
    dense_output(grid, rod_c, loads, Y, node_s, mid_s, shape, directors)
    if np.abs(shape - positions).max() > gap_limit:
        return CASE_NOT_SHOT
    h = state_floor + STATE_STEP * np.abs(x).max()
    r_plus, r_minus = np.empty(3), np.empty(3)
    for a in range(3):
        x[a] += h
        _residual(x, grid, rod_c, loads, work, Y, r_plus)
        x[a] -= 2.0 * h
        _residual(x, grid, rod_c, loads, work, Y, r_minus)
        x[a] += h
        for b in range(3):
            J[b, a] = (r_plus[b] - r_minus[b]) / (2.0 * h)
    det = _det3(J)
    if det == 0.0 or not np.isfinite(det):
        return CASE_SINGULAR
    return CASE_OK


@njit(cache=True)
def tip_sensitivities(packed, ints, params, positions, steps, gap_limit, d_tip, status):
    """The tip's derivatives of every case into ``d_tip`` (m, 3, k) and each case's outcome
    into ``status`` (m,): :data:`CASE_OK`, :data:`CASE_NOT_SHOT` or :data:`CASE_SINGULAR`.

    ``packed`` (2 k + 1, size) the models' float arrays, ``ints`` their shared int array,
    ``params`` (m, P) each case's weights of the family's parts (base first), ``positions``
    (m, n+1, 3) each case's shape, ``steps`` (k,) the parameters' steps and ``gap_limit`` (m)
    how far a shape may be from its shooting equilibrium's and still be it
    (:func:`equilibrium`).
    """
    cbasis, grid, rod_c, lengths, node_s, mid_s, tol, max_iterations = unpack(packed[0], ints)
    nm, S = lengths.shape[0], grid[0].shape[0]
    loads, work, Y = buffers(nm, S)
    side_loads = buffers(nm, S)[0]
    shape = np.empty((node_s.shape[0], 3))
    directors = np.empty((mid_s.shape[0], 3, 3))
    r_plus, r_minus, tip_plus, tip_minus = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    J, Jinv = np.empty((3, 3)), np.empty((3, 3))
    dr, x, moved = np.empty(3), np.empty(3), np.empty(3)
    for i in range(params.shape[0]):
        combine_loads(cbasis, params[i], lengths, loads)
        scale = tol[1]
        for q in range(params.shape[1]):
            scale += abs(params[i, q]) * tol[4 + q]
        status[i] = equilibrium(grid, rod_c, loads, lengths, node_s, mid_s, positions[i],
                                tol[0] * scale, max_iterations, STATE_STEP * tol[1],
                                gap_limit, work, Y, x, shape, directors, J)
        if status[i] != CASE_OK:
            continue
        _inverse3(J, Jinv)
        for j in range(steps.shape[0]):
            for side in range(2):
                data = unpack(packed[1 + 2 * j + side], ints)
                combine_loads(data[0], params[i], data[3], side_loads)
                _residual(x, data[1], data[2], side_loads, work, Y,
                          r_plus if side == 0 else r_minus)
            for b in range(3):
                dr[b] = (r_plus[b] - r_minus[b]) / (2.0 * steps[j])
            for side in range(2):
                data = unpack(packed[1 + 2 * j + side], ints)
                combine_loads(data[0], params[i], data[3], side_loads)
                sign = -steps[j] if side == 0 else steps[j]  # x + h dx, dx = -Jinv dr
                for a in range(3):
                    moved[a] = x[a] + sign * (Jinv[a, 0] * dr[0] + Jinv[a, 1] * dr[1]
                                              + Jinv[a, 2] * dr[2])
                _residual(moved, data[1], data[2], side_loads, work, Y, r_plus)
                tip_output(data[1], data[2], side_loads, Y, data[4],
                           tip_plus if side == 0 else tip_minus)
            for b in range(3):
                d_tip[i, b, j] = (tip_plus[b] - tip_minus[b]) / (2.0 * steps[j])
