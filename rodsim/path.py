"""The compiled walk along a path of load cases: warm starts, stability, critical points.

Each case starts from the equilibrium of the previous one (a secant prediction when the cases
lie on a line, else load continuation), so the path is a quasi-static loading history. After
each case the stability of the state is checked (:mod:`rodsim.stability`). Where it is lost
between two cases, the critical load is located by bisection and the path leaves the unstable
branch for a stable one (a push along the unstable mode, then the gradient flow); where the
continuation cannot pass (a fold, a limit point), the load is located as far as continuation
reached and the state settles from there (a snap-through). A case is reported unstable only
when no stable state was found from it.

The helpers of :func:`solve_cases` are inlined into it (see "Compile cost" in
:mod:`rodsim.kernels`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rodsim.kernels import (
    STATUS_MAX_ITER,
    STATUS_OK,
    _mm,
    continuation,
    jacobian_store,
    loads_at,
    newton,
    node_positions,
    plain,
    relative_rotation_vector,
    rotation_matrix,
    stretch_vectors,
)
from rodsim.stability import push_direction, settle, stability
from rodsim.status import CriticalKind

#: Relative precision of a located critical load (bisection on the loss of stability).
CRITICAL_RTOL = 1e-6
# numba reads module globals as compile-time constants: plain ints named after CriticalKind
NO_CRITICAL = int(CriticalKind.NONE)
BIFURCATION = int(CriticalKind.BIFURCATION)
LIMIT_POINT = int(CriticalKind.LIMIT_POINT)
#: A failed continuation is a limit point when the margin of the last state reached is below
#: this (in units of EI / L^2): the tangent was about to become singular there.
FOLD_MARGIN = 0.05


@njit(cache=True, inline="always")
def extrapolate_directors(Q_prev: np.ndarray, Q: np.ndarray, t: float, out: np.ndarray) -> None:
    """Secant predictor on SO(3): turn each element on from ``Q`` by ``t`` times the rotation
    that took it from ``Q_prev`` to ``Q`` (``out = exp(t log(Q Q_prev^T)) Q``)."""
    v = np.empty(3)
    rot = np.empty((3, 3))
    for i in range(Q.shape[0]):
        relative_rotation_vector(Q_prev[i], Q[i], v)
        for a in range(3):
            v[a] = -t * v[a]
        rotation_matrix(v, rot)
        _mm(rot, Q[i], out[i])


@njit(cache=True)
def secant_ratio(p_prev, p_here, p_next) -> float:
    """``t`` with ``p_next - p_here = t (p_here - p_prev)``, or 0 when the three are not on a
    line (then a secant prediction would point the wrong way)."""
    # scalar loops, not array expressions: the same sums in the same order, and no temporary
    # arrays to compile in every kernel that calls this one
    s11 = s22 = s12 = 0.0
    for q in range(p_here.shape[0]):
        d1 = p_here[q] - p_prev[q]
        d2 = p_next[q] - p_here[q]
        s11 += d1 * d1
        s22 += d2 * d2
        s12 += d1 * d2
    n1 = np.sqrt(s11)
    n2 = np.sqrt(s22)
    if n1 == 0.0 or n2 == 0.0:
        return 0.0
    cosine = s12 / (n1 * n2)
    return n2 / n1 if cosine > 1.0 - 1e-9 else 0.0


@njit(cache=True, inline="always")
def _flow(rod_data, load_data, Q, weights, scale, settings):
    """The gradient flow from ``Q`` (an equilibrium at a nearby load) to an equilibrium at
    ``load_data``: the quasi-static step that cannot jump to another branch the way a Newton
    step may. Returns ``(stable, residual)``; ``Q`` holds the end state (stable or not)."""
    tolerance, max_iterations, max_rotation_step, _ = settings
    nb = weights.shape[0]
    status, _, residual = settle(
        rod_data,
        load_data,
        Q,
        np.zeros((nb, 3)),
        weights,
        0.5 * scale,
        tolerance,
        max_iterations,
        max_rotation_step,
    )
    if status != STATUS_OK:
        return False, residual
    probe = np.ones((nb, 3))
    negative, _ = stability(
        rod_data, load_data, Q, weights, probe, plain(False), jacobian_store(nb), scale
    )
    return negative == 0, residual


@njit(cache=True, inline="always")
def located(lo, hi, span, here) -> bool:
    """Whether a bisection between the fractions ``lo`` and ``hi`` of a load step of length
    ``span`` has located the critical load at ``here`` (the parameters) to
    :data:`CRITICAL_RTOL`."""
    return (hi - lo) * span <= CRITICAL_RTOL * np.sqrt((here * here).sum())


@njit(cache=True, inline="always")
def _locate_loss(rod_data, basis, good, p_from, p_to, settings, weights, scale):
    """Parameters where stability is lost between the stable ``good`` at ``p_from`` and
    ``p_to``, by bisection to :data:`CRITICAL_RTOL`; each probe follows the gradient flow from
    the last stable probe."""
    lo, hi = 0.0, 1.0
    delta = p_to - p_from
    span = np.sqrt((delta * delta).sum())
    below = good.copy()
    trial = good.copy()
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        here = p_from + mid * delta
        if located(lo, hi, span, here):
            break
        trial[:] = below
        stable, _ = _flow(rod_data, loads_at(here, basis), trial, weights, scale, settings)
        if stable:
            lo = mid
            below[:] = trial
        else:
            hi = mid
    return p_from + 0.5 * (lo + hi) * delta


@njit(cache=True, inline="always")
def _settle_stable(rod_data, load_data, Q, mode, lowest, weights, scale, settings, base):
    """Look for a stable state at ``load_data`` from the equilibrium ``Q`` whose lowest
    eigenvalue ``lowest`` < 0 has the eigenvector ``mode``. Returns ``(found, iterations,
    residual, lowest)``; ``Q`` and ``mode`` are updated only when a state was found."""
    tolerance, max_iterations, max_rotation_step, _ = settings
    trial = Q.copy()
    probe = mode.copy()
    iterations = 0
    for _ in range(3):
        push = probe.copy()
        push_direction(rod_data, load_data, trial, push, base)
        mu = max(2.0 * abs(lowest), 0.1 * scale)
        status, used, residual = settle(
            rod_data,
            load_data,
            trial,
            push,
            weights,
            mu,
            tolerance,
            max_iterations,
            max_rotation_step,
        )
        iterations += used
        if status != STATUS_OK:
            break
        negative, lowest = stability(
            rod_data,
            load_data,
            trial,
            weights,
            probe,
            plain(True),
            jacobian_store(weights.shape[0]),
            scale,
        )
        if negative == 0:
            Q[:] = trial
            mode[:] = probe
            return True, iterations, residual, lowest
    return False, iterations, np.inf, lowest


@njit(cache=True)
def solve_cases(rod_data, basis, Q, p_start, params, base, settings, weights, scale, check):
    """Solve a path of load cases, each warm-started from the last equilibrium reached.

    ``Q`` is a stable equilibrium at ``p_start``; ``params`` (m, P) lists the cases in path
    order; ``weights`` are the free elements' lengths (the metric of the eigenproblem) and
    ``scale`` = EI / L^2 (the margin's unit). Returns per case ``positions (m, n+1, 3)``,
    ``directors (m, n, 3, 3)`` (NaN where a case failed), ``status``, ``iterations``,
    ``residual``, ``load_steps``, ``unstable_modes``, ``lowest`` (lowest eigenvalue of
    ``K v = lambda M v``), ``critical (m, P)`` (parameters of a critical point crossed on the
    way to the case, NaN if none) and ``critical_kind``. With ``check`` False the stability
    of the states is not examined (``unstable_modes`` -1, ``lowest`` NaN): for benchmarks.
    """
    tolerance, max_iterations, max_rotation_step, _ = settings
    m = params.shape[0]
    n = Q.shape[0]
    nb = weights.shape[0]
    positions = np.full((m, n + 1, 3), np.nan)
    directors = np.full((m, n, 3, 3), np.nan)
    status = np.zeros(m, dtype=np.int32)
    iterations = np.zeros(m, dtype=np.int32)
    residual = np.zeros(m)
    load_steps = np.zeros(m, dtype=np.int32)
    unstable = np.zeros(m, dtype=np.int32)
    lowest = np.full(m, np.nan)
    critical = np.full(params.shape, np.nan)
    kind = np.full(m, NO_CRITICAL, dtype=np.int8)
    mode = np.empty((nb, 3))
    for r in range(nb):
        for a in range(3):
            mode[r, a] = 1.0 + 0.1 * np.sin(3.0 * r + a)  # not orthogonal to any mode
    p_here = p_start.copy()
    p_prev = p_start.copy()
    have_prev = False
    here_stable = True
    w = np.empty((n, 3))
    good = Q.copy()
    prev = Q.copy()
    trial = Q.copy()
    keep = jacobian_store(nb)
    fresh = jacobian_store(nb)  # never filled: asks for the tangent at the state itself
    for c in range(m):
        good[:] = Q
        load_data = loads_at(params[c], basis)
        st = STATUS_MAX_ITER
        it = 0
        res = np.inf
        t = secant_ratio(p_prev, p_here, params[c]) if have_prev else 0.0
        steps = 0
        if t > 0.0:
            extrapolate_directors(prev, Q, t, trial)
            st, it, res = newton(
                rod_data, load_data, trial, tolerance, max_iterations, max_rotation_step, keep
            )
            steps = 1
            if st == STATUS_OK:
                Q[:] = trial
        reached = 1.0
        if t <= 0.0:
            keep[3][0] = 0
        if st != STATUS_OK:
            st, it2, res, steps, reached = continuation(
                rod_data, basis, Q, p_here, params[c], settings, keep
            )
            it += it2
        negative = 0
        value = np.nan
        switched = False  # left the branch of the previous case: no secant from across it
        if st == STATUS_OK and not check:
            negative = -1
        elif st == STATUS_OK:
            negative, value = stability(
                rod_data, load_data, Q, weights, mode, plain(True), keep, scale
            )
            if negative > 0 and keep[3][0] == 1:
                # the reused tangent was one Newton step off: confirm with the exact one
                negative, value = stability(
                    rod_data, load_data, Q, weights, mode, plain(True), fresh, scale
                )
            if negative > 0 and here_stable:
                # Newton may have jumped to an unstable branch: the flow from the last stable
                # state follows the branch the rod is on
                trial[:] = good
                stable, settled = _flow(rod_data, load_data, trial, weights, scale, settings)
                if stable:
                    Q[:] = trial
                    negative, value = stability(
                        rod_data, load_data, Q, weights, mode, plain(True), fresh, scale
                    )
                    res = settled
            if negative > 0:
                if here_stable:
                    critical[c] = _locate_loss(
                        rod_data, basis, good, p_here, params[c], settings, weights, scale
                    )
                    kind[c] = BIFURCATION
                found, used, settled, value2 = _settle_stable(
                    rod_data, load_data, Q, mode, value, weights, scale, settings, base
                )
                it += used
                if found:
                    negative, value, res = 0, value2, settled
                    switched = True
        elif here_stable and check:
            # Q is the last equilibrium continuation reached; is it at a fold?
            p_reached = p_here + reached * (params[c] - p_here)
            probe = mode.copy()
            _, near = stability(
                rod_data, loads_at(p_reached, basis), Q, weights, probe, plain(True), fresh, scale
            )
            if near < FOLD_MARGIN * scale:
                critical[c] = p_reached
                kind[c] = LIMIT_POINT
            # past a fold the rod snaps: settle at the target load from where it was left
            trial[:] = Q
            mu = 0.5 * scale
            st2, used, settled = settle(
                rod_data,
                load_data,
                trial,
                np.zeros((nb, 3)),
                weights,
                mu,
                tolerance,
                max_iterations,
                max_rotation_step,
            )
            it += used
            if st2 == STATUS_OK:
                negative, value = stability(
                    rod_data, load_data, trial, weights, probe, plain(True), fresh, scale
                )
                if negative == 0:
                    Q[:] = trial
                    mode[:] = probe
                    st = STATUS_OK
                    res = settled
                    switched = True
        status[c], iterations[c], residual[c], load_steps[c] = st, it, res, steps
        if st == STATUS_OK:
            prev[:] = good
            p_prev[:] = p_here
            have_prev = not switched
            p_here[:] = params[c]
            _, sigma0, N, _ = loads_at(p_here, basis)
            stretch_vectors(Q, N, rod_data[1], sigma0, rod_data[6], w)
            positions[c] = node_positions(Q, w, rod_data[0], base)
            directors[c] = Q
            unstable[c] = negative
            lowest[c] = value
            here_stable = negative == 0
        else:
            Q[:] = good
    return (
        positions,
        directors,
        status,
        iterations,
        residual,
        load_steps,
        unstable,
        lowest,
        critical,
        kind,
    )
