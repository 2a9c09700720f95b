"""What the Jacobian of the log-parameters tells about them: which the tips depend on, which
directions they cannot see, which are determined, and which ran off."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from pipelines.calibrate.least_squares import RANK_RTOL, UNSEEN_RTOL

#: A parameter with this much of its axis in an unseen direction is not separated.
ENTANGLED = 1e-2
#: A fit that moved this far (log) along a direction the data no longer see ran off.
RUNAWAY = 1e-3


def identifiability(J: np.ndarray, names: Sequence[str]) -> dict[str, Any]:
    """What the Jacobian ``J`` (n, p) of the log-parameters tells about them: the rank, the
    unseen ``directions`` in log-parameters, which are determined, ``inverse`` (the
    pseudo-inverse of ``J^T J`` on the determined ones), the singular values of the
    column-scaled ``J``, the unseen directions by name, and the collinearity index."""
    p = len(names)
    norms = np.linalg.norm(J, axis=0)
    seen = norms > UNSEEN_RTOL * norms.max() if p and norms.max() > 0 else norms > 0
    directions: list[np.ndarray] = []
    entangled = np.zeros(p)
    inverse = np.zeros((p, p))
    singular: np.ndarray = np.zeros(0)
    rank = 0
    if seen.any():
        U, singular, Vt = np.linalg.svd(J[:, seen] / norms[seen], full_matrices=False)
        keep = singular > RANK_RTOL * singular[0]
        rank = int(keep.sum())
        for v in Vt[~keep]:
            d = np.zeros(p)
            d[seen] = v / norms[seen]
            directions.append(d / np.abs(d).max())
        if (~keep).any():
            entangled[seen] = np.linalg.norm(Vt[~keep], axis=0)
        scaled = (Vt[keep].T / singular[keep] ** 2) @ Vt[keep]
        inverse[np.ix_(seen, seen)] = scaled / np.outer(norms[seen], norms[seen])
    for k in np.flatnonzero(~seen):
        d = np.zeros(p)
        d[k] = 1.0
        directions.append(d)
    determined = seen & (entangled < ENTANGLED)
    gamma = None
    if determined.any():
        sub = J[:, determined] / norms[determined]
        smallest = np.linalg.svd(sub, compute_uv=False).min()
        gamma = float(1.0 / smallest) if smallest > 0 else math.inf
    separated = [
        {names[k]: round(float(d[k]), 4) for k in range(p) if abs(d[k]) > 0.05}
        for d in directions
    ]
    return {
        "rank": rank,
        "directions": directions,
        "determined": determined,
        "inverse": inverse,
        "singular": tuple(float(s) for s in singular),
        "not_separated": tuple(separated),
        "gamma": gamma,
    }


def runaway(theta: np.ndarray, directions: list[np.ndarray]) -> list[int]:
    """Parameters the fit drove along a direction the data no longer see at the end, by more
    than :data:`RUNAWAY` (to where the tips no longer depend on them, e.g. a shear stiffness
    growing without bound): the one that dominates each such direction."""
    out = []
    for d in directions:
        if abs(float(theta @ d) / float(np.linalg.norm(d))) > RUNAWAY:
            out.append(int(np.argmax(np.abs(d))))
    return sorted(set(out))
