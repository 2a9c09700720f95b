"""The workspace on its (Fe, Fc) grid: outputs, convergence, tips, stability, study differences.

Every array here is read from ``workspace.nc`` as loaded in :class:`reports.data.RunData`
(or from ``surrogates.nc``: fit.json's polynomials as the fit stage evaluated them on the same
grid), shaped (nFe, nFc). A flag variable's codes are named by its own CF attributes
(``flag_values``, ``flag_meanings``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from reports import surrogates
from reports.data import RunData


def grid_values(data: RunData) -> dict[str, np.ndarray]:
    """Return the (Fe, Fc) grid of the workspace as two broadcast 2-D arrays.

    Parameters
    ----------
    data : RunData
        The loaded run; its ``Fe`` and ``Fc`` coordinates give the grid.

    Returns
    -------
    dict
        ``{"Fe": array (nFe, 1), "Fc": array (1, nFc)}`` in newtons.
    """
    fe = data.workspace["Fe"].values.astype(float)
    fc = data.workspace["Fc"].values.astype(float)
    return {"Fe": fe[:, None], "Fc": fc[None, :]}


def surrogate_on_grid(data: RunData, name: str) -> np.ndarray:
    """The surrogate of output ``name`` on the workspace grid (Fe, Fc), as ``surrogates.nc``
    holds it.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.surrogates`` must not be None.
    name : str
        A variable of ``surrogates.nc`` on (Fe, Fc): an output of ``fit.json`` (e.g.
        ``"ux"``), or ``study_x``, ``ours_x``, ...

    Returns
    -------
    numpy.ndarray
        Array of shape (nFe, nFc) in the output's units.
    """
    assert data.surrogates is not None
    return surrogates.on_grid(data.surrogates, name)


def output_on_grid(data: RunData, name: str) -> np.ndarray:
    """Return workspace variable ``name`` as an (Fe, Fc) array.

    Parameters
    ----------
    data : RunData
        The loaded run.
    name : str
        A data variable over (Fe, Fc), e.g. ``"ux"``.

    Returns
    -------
    numpy.ndarray
        Array of shape (nFe, nFc).
    """
    return data.workspace[name].transpose("Fe", "Fc").values.astype(float)


def converged_grid(data: RunData) -> np.ndarray:
    """Return a boolean (Fe, Fc) array, True where the rod solve converged.

    Parameters
    ----------
    data : RunData
        The loaded run; without a ``converged`` variable every case counts as converged.

    Returns
    -------
    numpy.ndarray
        Boolean array of shape (nFe, nFc).
    """
    ws = data.workspace
    if "converged" not in ws:
        return np.ones((ws.sizes["Fe"], ws.sizes["Fc"]), dtype=bool)
    return ws["converged"].transpose("Fe", "Fc").values.astype(int) == 1


def centerlines_at(data: RunData, fe_index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Chamber forces, centrelines and convergence of the cases at one tip load.

    Parameters
    ----------
    data : RunData
        The loaded run; its workspace must hold ``centerline``.
    fe_index : int
        Index of the tip load into the ``Fe`` coordinate.

    Returns
    -------
    fc : numpy.ndarray
        The ``Fc`` coordinate [N], shape (nFc,).
    lines : numpy.ndarray
        Centreline node positions [m], shape (nFc, nnode, 3).
    ok : numpy.ndarray
        Boolean array of shape (nFc,), True where the rod solve converged.
    """
    ws = data.workspace
    fc = ws["Fc"].values.astype(float)
    lines = ws["centerline"].isel(Fe=fe_index).transpose("Fc", "node", "xyz").values
    return fc, lines, converged_grid(data)[fe_index]


def tip_xz(data: RunData) -> tuple[np.ndarray, np.ndarray, bool]:
    """Tip x and z over (Fe, Fc): positions when the workspace has them, else displacements.

    Parameters
    ----------
    data : RunData
        The loaded run; its workspace may lack ``x`` and ``z``.

    Returns
    -------
    x, z : numpy.ndarray
        Arrays of shape (nFe, nFc) [m].
    positions : bool
        True for tip positions ``x, z``, False for displacements ``ux, uz``.
    """
    if "x" in data.workspace and "z" in data.workspace:
        return output_on_grid(data, "x"), output_on_grid(data, "z"), True
    return output_on_grid(data, "ux"), output_on_grid(data, "uz"), False


def tip_band(data: RunData) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """The ``[uncertainty]`` band of the tip in the frame of :func:`tip_xz`: x low, x high,
    z low, z high over (Fe, Fc) [m], None when workspace.nc has no band of ux and uz.

    A position band is the displacement band moved by the rest tip (``x - ux``), so the band
    is drawn around the tips :func:`tip_xz` gives.
    """
    ws = data.workspace
    if not all(f"u{a}_{s}" in ws for a in "xz" for s in ("low", "high")):
        return None
    x, z, _ = tip_xz(data)
    rest_x, rest_z = x - output_on_grid(data, "ux"), z - output_on_grid(data, "uz")
    return (rest_x + output_on_grid(data, "ux_low"), rest_x + output_on_grid(data, "ux_high"),
            rest_z + output_on_grid(data, "uz_low"), rest_z + output_on_grid(data, "uz_high"))


@dataclass(frozen=True)
class Margin:
    """A stability margin ``workspace.nc`` may carry over (Fe, Fc), as the page names it.

    Attributes
    ----------
    variable : str
        The workspace variable, e.g. ``"conjugate_margin"``.
    name : str
        Its name on the page, e.g. ``"conjugate-point margin"``.
    scale : str
        What its numbers are measured in (the variable's ``units`` is "1" for both), e.g.
        ``"EI/L²"``; below 0 is unstable for every margin listed.
    description : str
        What the number is, in a few words, for the figure's caption.
    """

    variable: str
    name: str
    scale: str
    description: str


MARGINS = (
    Margin(
        "conjugate_margin",
        "conjugate-point margin",
        "det T; 1 unloaded, 0 critical",
        "least det T along the rod of the Jacobi fields started at the free tip: 1 unloaded, "
        "0 at a critical load",
    ),
    Margin(
        "stability_margin",
        "stability margin",
        "EI/L²",
        "lowest eigenvalue of the tangent stiffness in units of EI/L²",
    ),
)
"""The margins ``workspace.nc`` may carry, in order of preference: :func:`stability_grids`
shows the first the file has with a finite value. ``conjugate_margin`` comes first because in a
file of both (the conjugate-point test decided most cases, the discrete tangent a few) it is the
one finite on most cases; a file of the tangent alone has it NaN throughout, or not at all (older
files), and shows ``stability_margin``."""


def stability_missing(data: RunData) -> list[str]:
    """What ``workspace.nc`` lacks for the report to show its stability.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    list of str
        Empty when the workspace has ``stable`` and at least one of :data:`MARGINS`; else
        what is missing: ``"conjugate_margin or stability_margin"`` (no margin at all) and/or
        ``"stable"``.
    """
    ws = data.workspace
    missing = []
    if not any(m.variable in ws for m in MARGINS):
        missing.append(" or ".join(m.variable for m in MARGINS))
    if "stable" not in ws:
        missing.append("stable")
    return missing


def flag_meanings(attrs: dict[str, Any]) -> dict[int, str]:
    """The meaning of each code of a CF flag variable, from its ``flag_values`` and
    ``flag_meanings`` attributes.

    Parameters
    ----------
    attrs : dict
        The variable's attributes.

    Returns
    -------
    dict of int to str
        Code to meaning as the file spells it (``limit_point``); empty when the attributes are
        absent or do not pair up.

    Examples
    --------
    >>> flag_meanings({"flag_values": [0, 1, 2], "flag_meanings": "none bifurcation limit_point"})
    {0: 'none', 1: 'bifurcation', 2: 'limit_point'}
    >>> flag_meanings({"flag_values": [0, 1], "flag_meanings": "none"})
    {}
    """
    values = np.atleast_1d(np.asarray(attrs.get("flag_values", []))).ravel()
    meanings = str(attrs.get("flag_meanings", "")).split()
    if values.size != len(meanings):
        return {}
    try:
        codes = [int(v) for v in values]
    except (TypeError, ValueError):
        return {}
    return dict(zip(codes, meanings, strict=True))


def flag_names(attrs: dict[str, Any]) -> dict[int, str]:
    """Names of the codes of a CF flag variable: :func:`flag_meanings` with underscores shown
    as spaces.

    Parameters
    ----------
    attrs : dict
        The variable's attributes.

    Returns
    -------
    dict of int to str
        Code to name; empty when the attributes are absent or do not pair up.

    Examples
    --------
    >>> flag_names({"flag_values": [0, 1, 2], "flag_meanings": "none bifurcation limit_point"})
    {0: 'none', 1: 'bifurcation', 2: 'limit point'}
    >>> flag_names({})
    {}
    """
    return {c: m.replace("_", " ") for c, m in flag_meanings(attrs).items()}


@dataclass
class StabilityGrids:
    """The stability variables of ``workspace.nc`` on the (Fe, Fc) grid, as the file states them.

    Attributes
    ----------
    margin : numpy.ndarray
        The margin the file has (:attr:`margin_source`), shape (nFe, nFc), in that margin's
        scale (EI/L² for ``stability_margin``, det T for ``conjugate_margin``); NaN where the
        file has none.
    margin_source : Margin
        Which of :data:`MARGINS` ``margin`` is, with its page name and scale.
    stable : numpy.ndarray
        Boolean (nFe, nFc): converged and ``stable == 1``.
    unstable : numpy.ndarray
        Boolean (nFe, nFc): converged but ``stable == 0``.
    failed : numpy.ndarray
        Boolean (nFe, nFc): not converged (``status != 0``, else ``converged == 0``); the
        three masks do not overlap and together cover the grid.
    critical : list of dict
        One entry per Fc with a finite ``critical_Fe``: ``Fc``, ``Fe`` [N], ``code`` (the
        value of ``critical_kind``, or None without that variable), ``kind`` (the code's
        meaning in the variable's ``flag_meanings``, e.g. ``"limit_point"``; None when the
        file names no meaning for it) and ``kind_name`` (as the page shows it).
    decided_by : dict of str to int or None
        Converged cases per test that decided their stability, from ``stability_test``: the
        test's name (its ``flag_meanings`` entry with spaces, e.g. ``"conjugate points"``;
        ``"code 5"`` for a code the file does not name) to the number of cases, in the order
        of the codes, tests deciding no case left out; None when the file has no
        ``stability_test``.
    """

    margin: np.ndarray
    margin_source: Margin
    stable: np.ndarray
    unstable: np.ndarray
    failed: np.ndarray
    critical: list[dict[str, Any]]
    decided_by: dict[str, int] | None


def stability_grids(data: RunData) -> StabilityGrids | None:
    """Read the stability variables of the workspace; None when it has none (older files).

    Parameters
    ----------
    data : RunData
        The loaded run; it needs ``stable`` and at least one of the margins of
        :data:`MARGINS` over (Fe, Fc), and may have ``status`` and ``stability_test`` (over
        (Fe, Fc)), ``critical_Fe`` and ``critical_kind`` (over Fc).

    Returns
    -------
    StabilityGrids or None
        The file's values, or None when :func:`stability_missing` names anything. The margin
        is the first of :data:`MARGINS` the file has with a finite value, else the first it
        has.
    """
    ws = data.workspace
    if stability_missing(data):
        return None
    present = [m for m in MARGINS if m.variable in ws]
    values = {m.variable: output_on_grid(data, m.variable) for m in present}
    source = next((m for m in present if np.isfinite(values[m.variable]).any()), present[0])
    stable = output_on_grid(data, "stable") == 1
    if "status" in ws:
        converged = output_on_grid(data, "status") == 0
    else:
        converged = converged_grid(data)
    return StabilityGrids(
        margin=values[source.variable],
        margin_source=source,
        stable=converged & stable,
        unstable=converged & ~stable,
        failed=~converged,
        critical=_critical_loads(data),
        decided_by=_decided_by(data, converged),
    )


def _critical_loads(data: RunData) -> list[dict[str, Any]]:
    """The finite ``critical_Fe`` entries with their kinds (:attr:`StabilityGrids.critical`)."""
    ws = data.workspace
    critical: list[dict[str, Any]] = []
    if "critical_Fe" not in ws or ws["critical_Fe"].dims != ("Fc",):
        return critical
    fc = ws["Fc"].values.astype(float)
    crit = ws["critical_Fe"].values.astype(float)
    has_kind = "critical_kind" in ws and ws["critical_kind"].dims == ("Fc",)
    codes = ws["critical_kind"].values if has_kind else None
    meanings = flag_meanings(dict(ws["critical_kind"].attrs)) if has_kind else {}
    for j in np.flatnonzero(np.isfinite(crit)):
        code = int(codes[j]) if codes is not None else None
        kind = meanings.get(code) if code is not None else None
        if code is None:
            name = "—"
        elif kind is None:
            name = f"code {code}"
        else:
            name = kind.replace("_", " ")
        critical.append(
            {"Fc": float(fc[j]), "Fe": float(crit[j]), "code": code, "kind": kind,
             "kind_name": name}
        )
    return critical


def _decided_by(data: RunData, converged: np.ndarray) -> dict[str, int] | None:
    """Converged cases per code of ``stability_test``, by the file's names
    (:attr:`StabilityGrids.decided_by`); None without that variable."""
    ws = data.workspace
    if "stability_test" not in ws:
        return None
    names = flag_names(dict(ws["stability_test"].attrs))
    codes = output_on_grid(data, "stability_test")[converged].astype(int)
    return {
        names.get(int(code), f"code {code}"): int(count)
        for code, count in zip(*np.unique(codes, return_counts=True), strict=True)
    }


def study_target(data: RunData, name: str) -> tuple[np.ndarray, str]:
    """The workspace quantity a study polynomial is compared with, on the (Fe, Fc) grid.

    Parameters
    ----------
    data : RunData
        The loaded run.
    name : str
        ``"x"`` (Table 1: the tip's horizontal coordinate, ``ux`` when the file has no ``x``)
        or ``"z"`` (Table 2: the tip's vertical displacement ``uz``).

    Returns
    -------
    values : numpy.ndarray
        Shape (nFe, nFc) [m].
    variable : str
        The workspace variable used.
    """
    if name == "x":
        variable = "x" if "x" in data.workspace else "ux"
    else:
        variable = "uz"
    return output_on_grid(data, variable), variable


def study_difference(data: RunData, name: str) -> np.ndarray:
    """The study's polynomial minus our rod on the workspace grid, NaN where not converged.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.study_evaluated`` must be True.
    name : str
        ``"x"`` or ``"z"``.

    Returns
    -------
    numpy.ndarray
        Shape (nFe, nFc) [m].
    """
    values, _ = study_target(data, name)
    diff = surrogate_on_grid(data, f"study_{name}") - values
    return np.where(converged_grid(data), diff, np.nan)
