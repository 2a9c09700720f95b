"""The methods section: the values its equations are written with, and the references.

The equations themselves are MathML in ``templates/methods.html``; here are the run's own
numbers the text quotes beside them (the solver, its steps, the chamber's lever arm and bore,
the FEM's mesh), each read from workspace.nc, its config or validation.nc, and the
references the section cites.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from reports.data import RunData, config_section
from reports.html import _finite as _number


class Reference(NamedTuple):
    """One cited work."""

    key: str
    """Anchor and label on the page (``gazzola2018``)."""
    text: str
    """Authors, year, title and where it appeared."""
    doi: str | None
    """Its DOI, None when the source states none."""


SEED_TITLE = ("A practicable approach for stability analysis in soft robotics: A workspace "
              "analysis for a real soft robot")
"""The seed study's title, as its text gives it (it names no authors, journal or DOI)."""

REFERENCES = (
    Reference("study", f"The seed study: “{SEED_TITLE}” (research article; the text this "
              "run redoes gives no authors, journal or DOI).", None),
    Reference("gazzola2018", "Gazzola M., Dudte L. H., McCormick A. G., Mahadevan L. (2018). "
              "Forward and inverse problems in the mechanics of soft filaments. Royal Society "
              "Open Science 5, 171628.", "10.1098/rsos.171628"),
    Reference("antman2005", "Antman S. S. (2005). Nonlinear Problems of Elasticity, 2nd ed. "
              "Springer, Applied Mathematical Sciences 107.", "10.1007/0-387-27649-1"),
    Reference("till2019", "Till J., Aloi V., Rucker C. (2019). Real-time dynamics of soft and "
              "continuum robots based on Cosserat rod models. The International Journal of "
              "Robotics Research 38(6), 723–746.", "10.1177/0278364919842269"),
    Reference("cowper1966", "Cowper G. R. (1966). The shear coefficient in Timoshenko's beam "
              "theory. Journal of Applied Mechanics 33(2), 335–340.", "10.1115/1.3625046"),
    Reference("barber2021", "Barber R. F., Candès E. J., Ramdas A., Tibshirani R. J. (2021). "
              "Predictive inference with the jackknife+. The Annals of Statistics 49(1), "
              "486–507.", "10.1214/20-AOS1965"),
    Reference("lei2018", "Lei J., G'Sell M., Rinaldo A., Tibshirani R. J., Wasserman L. (2018). "
              "Distribution-free predictive inference for regression. Journal of the American "
              "Statistical Association 113(523), 1094–1111.", "10.1080/01621459.2017.1307116"),
)
"""The works the page cites, in the order of the methods section."""


def section(data: RunData) -> dict[str, Any]:
    """The run's values the methods section quotes.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict
        ``method`` (``[solver] method``, "" when not recorded), ``steps`` (its RK4 steps or
        None), ``elements`` (workspace.nc ``elements`` or None), ``certificate``,
        ``offset`` and ``inner_radius`` [m] (or None), ``mesh_size`` [m] of the FEM (None
        without validation.nc) and ``references`` (:data:`REFERENCES`).
    """
    solver = config_section(data.config, "solver")
    chambers = config_section(data.config, "robot", "chambers")
    attrs = data.workspace.attrs
    val = data.validation
    return {
        "method": str(solver.get("method", "")),
        "steps": _number(solver.get("shooting_steps")),
        "elements": _number(attrs.get("elements")),
        "certificate": str(solver.get("certificate", "")),
        "offset": _number(attrs.get("chamber_offset")),
        "inner_radius": _number(chambers.get("inner_radius")),
        "mesh_size": _number(val.attrs.get("mesh_size")) if val is not None else None,
        "references": [r._asdict() for r in REFERENCES],
    }
