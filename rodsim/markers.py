"""Points fixed to the rod's cross-sections (motion-capture markers) in a solved state.

A marker sits at arc length ``s`` of the unloaded rod, at ``offset`` in the section frame
(d1, d2, d3) of the cross-section there. In a solved state its lab position is the centreline
point at ``s`` plus the offset turned by that section's directors.

- The centreline between two nodes is the straight segment between them, as in the discrete
  rod (for the shooting solver's smooth centreline, a chord: O(h^2 kappa) off it, 5e-6 m on
  the default robot bent to its largest curvature).
- The directors are the elements' (each its frame at its middle): between two element
  middles the rotation from one to the next is taken at the share of the way ``s`` is
  (slerp), and beyond the first or the last middle it goes on at the same rate. A rod of
  constant curvature has its section frames exactly so; a node's frame is half-way between
  its two elements', as in the discrete rod.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from rodsim.rod import Rod
from rodsim.solution import Solution

__all__ = ["marker_positions"]


def marker_positions(
    rod: Rod, solution: Solution, arc_lengths: np.ndarray, offsets: np.ndarray
) -> np.ndarray:
    """Lab positions of markers in each solved case, m.

    Parameters
    ----------
    rod : Rod
        The rod ``solution`` was solved on.
    solution : Solution
        A single case or a path, with its centreline and directors (not ``tip_only``).
    arc_lengths : ndarray (m,)
        Each marker's arc length from the clamp along the unloaded rod, m, in [0, L].
    offsets : ndarray (m, 3)
        Each marker's offset from the centreline in the section frame (d1, d2, d3), m.

    Returns
    -------
    ndarray (..., m, 3)
        Positions, m; NaN where the case did not converge.

    Raises
    ------
    ValueError
        An arc length outside [0, L], or a solution without its centreline.

    Examples
    --------
    A marker 1 cm along d1 at the tip of a straight rod along -z (d1 = e_x at the clamp):

    >>> from rodsim import Loads, Module, Section, solve
    >>> section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e6, shear=1e6,
    ...                             linear_density=1.0)
    >>> rod = Rod((Module(1.0, 10, section),))
    >>> straight = solve(rod, Loads())
    >>> marker_positions(rod, straight, np.array([1.0, 0.5]),
    ...                  np.array([[0.01, 0.0, 0.0], [0.0, 0.0, 0.0]])).round(9).tolist()
    [[0.01, 0.0, -1.0], [0.0, 0.0, -0.5]]
    """
    s = np.asarray(arc_lengths, dtype=float)
    offsets = np.asarray(offsets, dtype=float).reshape(len(s), 3)
    nodes = np.concatenate([[0.0], np.cumsum(rod.rest_lengths)])
    if np.any(~np.isfinite(s)) or np.any(s < 0.0) or np.any(s > nodes[-1] * (1 + 1e-12)):
        raise ValueError(f"marker arc lengths must lie in [0, {nodes[-1]:g}] m, got {s}")
    if solution.directors.shape[-3] != rod.elements:
        raise ValueError("markers need the solution's centreline and directors (not tip_only)")
    element = np.clip(np.searchsorted(nodes, s, side="right") - 1, 0, rod.elements - 1)
    share = (s - nodes[element]) / rod.rest_lengths[element]
    positions = solution.positions
    start, end = positions[..., element, :], positions[..., element + 1, :]
    centre = start + share[:, None] * (end - start)
    return centre + np.einsum("...mij,mj->...mi", _frames_at(rod, solution.directors, s),
                              offsets)


def _frames_at(rod: Rod, directors: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The section frames at arc lengths ``s`` as rotation matrices (..., m, 3, 3), columns
    d1, d2, d3 (lab): the element frames at their middles, interpolated on SO(3)."""
    # directors' rows are d1, d2, d3: the frame (columns d1, d2, d3) is their transpose
    frames = np.swapaxes(directors, -1, -2)
    if rod.elements == 1:
        return np.broadcast_to(frames[..., :1, :, :], (*frames.shape[:-3], len(s), 3, 3))
    middles = np.concatenate([[0.0], np.cumsum(rod.rest_lengths)])[:-1] + 0.5 * rod.rest_lengths
    first = np.clip(np.searchsorted(middles, s, side="right") - 1, 0, rod.elements - 2)
    share = (s - middles[first]) / (middles[first + 1] - middles[first])
    shape = (*frames.shape[:-3], len(s), 3, 3)
    below = np.broadcast_to(frames[..., first, :, :], shape).reshape(-1, 3, 3)
    above = np.broadcast_to(frames[..., first + 1, :, :], shape).reshape(-1, 3, 3)
    turns = np.broadcast_to(share, shape[:-2]).reshape(-1)
    good = np.isfinite(below).all(axis=(1, 2)) & np.isfinite(above).all(axis=(1, 2))
    out = np.full((len(turns), 3, 3), np.nan)
    if good.any():
        lower = Rotation.from_matrix(below[good])
        step = (lower.inv() * Rotation.from_matrix(above[good])).as_rotvec()
        out[good] = (lower * Rotation.from_rotvec(turns[good, None] * step)).as_matrix()
    return out.reshape(shape)
