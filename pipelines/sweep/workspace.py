"""The content of ``workspace.nc`` (schema in docs/CONTRACTS.md): the solved arrays of a sweep
on the study's axes with their units, the robots' properties and the loading protocol."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipelines.config import Config, robots, study_axes
from pipelines.files.netcdf import Contents, Field
from pipelines.model import build_rod, chamber_pressure
from pipelines.version import __version__
from rodsim import Rod, Status
from rodsim.status import (
    critical_flag_attributes,
    flag_attributes,
    stability_test_flag_attributes,
)


@dataclass(frozen=True)
class _Layout:
    """The dims of workspace.nc's variables: the grid (every study axis, declared order), the
    paths (all but Fe) and the robots (the robot axes, with their shape)."""

    grid: tuple[str, ...]
    paths: tuple[str, ...]
    robots: tuple[str, ...]
    robot_shape: tuple[int, ...]

    def field(self, data, long_name: str, units: str, dims=None) -> Field:
        """A variable on ``dims`` (default the grid) with its long name and units."""
        return Field(self.grid if dims is None else dims, data,
                     {"long_name": long_name, "units": units})


def workspace_contents(
    config: Config, solved: dict[str, np.ndarray], elapsed: float
) -> Contents:
    """Assemble workspace.nc's contents (schema in docs/CONTRACTS.md) from the solved arrays
    on the study's axes (:func:`pipelines.sweep.solve.sweep_contents`)."""
    axes = study_axes(config)
    layout = _Layout(
        grid=tuple(a.name for a in axes),
        paths=tuple(a.name for a in axes if a.role != "load"),
        robots=tuple(a.name for a in axes if a.role == "robot"),
        robot_shape=tuple(len(a.values) for a in axes if a.role == "robot"),
    )
    rods = [build_rod(robot) for _, robot in robots(config)]
    chambers = [a for a in axes if a.role == "chamber"]
    data = {
        **_tip_fields(layout, solved["centerline"], rods),
        **_solve_fields(layout, solved),
        **_critical_fields(layout, solved, chambers),
    }
    coords = {
        a.name: Field((a.name,), a.values, {"long_name": a.long_name, "units": a.units})
        for a in axes
    }
    areas = np.array([r.modules[0].section.chamber_area for r in rods]).reshape(
        layout.robot_shape)
    for a in chambers:
        if a.chamber is not None:  # an actuator's axis is in its own unit only
            coords.update(_converted_coordinate(a, areas, layout.robots, layout.grid))
    if config.sweep.centerline:  # else ([sweep] centerline = false) the tips alone were kept
        data["centerline"] = layout.field(solved["centerline"], "rod centreline nodes", "m",
                                          (*layout.grid, "node", "xyz"))
        coords["node"] = Field(("node",), np.arange(solved["centerline"].shape[-2]),
                               {"long_name": "node index from the clamp"})
        coords["xyz"] = Field(("xyz",), np.array(["x", "y", "z"]))
    attrs = {
        "title": config.title,
        "softreach_version": __version__,
        "config": config.to_json(),
    }
    _add_robot_properties(layout, rods, data, attrs)
    attrs.update(
        {
            "chamber_positions_note": "chamber centres (d1, d2) in the section frame, m, "
            "chamber 1 first, flattened",
            "solve_time": elapsed,
            "units_note": "SI units: m, N, Pa, kg, s",
            "loading_protocol": _protocol(chambers, layout.robots),
        }
    )
    if layout.robots:
        attrs["robot_axes"] = list(layout.robots)
    return Contents(data, coords, attrs)


def _tip_fields(layout: _Layout, centerline: np.ndarray, rods: list[Rod]) -> dict[str, Field]:
    """The tip's position ``x y z`` and its displacement ``ux uy uz`` from the straight tip of
    each robot [m]."""
    tip = centerline[..., -1, :]
    # the straight tip of each robot, broadcast over the grid (robot axes may sit anywhere)
    straight = np.array([r.rest_tip for r in rods]).reshape(
        (*layout.robot_shape, 3))
    straight = _on_grid(straight, layout.robots, layout.grid)
    data = {
        axis: layout.field(tip[..., k], f"tip {axis} position (clamp at the origin)", "m")
        for k, axis in enumerate("xyz")
    }
    for k, axis in enumerate("xyz"):
        data[f"u{axis}"] = layout.field(
            tip[..., k] - straight[..., k],
            f"tip {axis} displacement from the unloaded, unactuated tip",
            "m",
        )
    return data


def _solve_fields(layout: _Layout, solved: dict[str, np.ndarray]) -> dict[str, Field]:
    """How each case's solve ended, and its stability with the test that decided it."""
    status = solved["status"]
    converged = status == Status.CONVERGED
    unstable = solved["unstable_modes"]
    return {
        "converged": layout.field(converged.astype(np.int8), "1 if the case converged", "1"),
        "status": Field(
            layout.grid,
            status.astype(np.int8),
            {"long_name": "how the rod solve ended (rodsim.Status)", **flag_attributes()},
        ),
        "iterations": layout.field(solved["iterations"].astype(np.int32), "Newton iterations",
                                   "1"),
        "residual": layout.field(solved["residual"], "max-norm of the torque balance", "N m"),
        "stable": layout.field(
            (converged & (unstable == 0)).astype(np.int8),
            "1 if the case converged to a stable equilibrium",
            "1",
        ),
        "unstable_modes": layout.field(
            np.where(converged, unstable, -1).astype(np.int8),
            "unstable modes: negative eigenvalues of the tangent stiffness, or conjugate "
            "points along the rod (-1 where not converged)",
            "1",
        ),
        "stability_test": Field(
            layout.grid,
            solved["stability_test"].astype(np.int8),
            {"long_name": "the test that decided the case's stability (rodsim.StabilityTest)",
             **stability_test_flag_attributes()},
        ),
        "conjugate_margin": layout.field(
            np.where(converged, solved["conjugate_margin"], np.nan),
            "conjugate-point margin: least det T along the rod of the Jacobi fields started at "
            "the free tip (1 unloaded, 0 at a critical load, < 0 past one; NaN where the test "
            "did not run)",
            "1",
        ),
        "stability_margin": layout.field(
            np.where(converged, solved["stability_margin"], np.nan),
            "lowest eigenvalue of the tangent stiffness per unit rotation and length, in units "
            "of EI/L^2 (an unloaded cantilever's lowest mode: pi^2/4 in bending, pi^2 GJ/(4 EI) "
            "in torsion, whichever is lower; < 0 unstable; NaN where "
            "the conjugate-point test decided without the tangent)",
            "1",
        ),
    }


def _critical_fields(layout: _Layout, solved: dict[str, np.ndarray],
                     chambers: list) -> dict[str, Field]:
    """Per path, the first tip load where stability is lost and the kind of that point."""
    where = "this Fc" if [a.name for a in chambers] == ["Fc"] else "this chamber state"
    return {
        "critical_Fe": layout.field(
            solved["critical_Fe"],
            f"first tip load along the path at {where} where stability is lost (NaN: none)",
            "N",
            layout.paths,
        ),
        "critical_kind": Field(
            layout.paths,
            solved["critical_kind"],
            {"long_name": "kind of that critical point (rodsim.CriticalKind)",
             **critical_flag_attributes()},
        ),
    }


def _add_robot_properties(layout: _Layout, rods: list[Rod], data: dict[str, Field],
                          attrs: dict[str, object]) -> None:
    """Each robot property (:func:`_robot_properties`) as a global attribute when every robot
    has the same value, else as a variable on the robot axes; so the chamber layout."""
    properties = [_robot_properties(r) for r in rods]
    for name, (value, units, long_name) in properties[0].items():
        if any(p[name][0] != value for p in properties):  # varies with a robot axis
            values = np.array([p[name][0] for p in properties]).reshape(layout.robot_shape)
            data[name] = layout.field(values, long_name, units, layout.robots)
        else:
            attrs[name] = value
    layouts = np.array([r.modules[0].section.chamber_positions.ravel() for r in rods])
    if np.any(layouts != layouts[0]):  # e.g. a study over robot.chambers.offset
        data["chamber_positions"] = layout.field(
            layouts.reshape((*layout.robot_shape, -1)), "chamber centres (d1, d2) in the "
            "section frame, chamber 1 first, flattened", "m",
            (*layout.robots, "chamber_coordinate"))
    else:
        attrs["chamber_positions"] = layouts[0].tolist()


def _robot_properties(rod: Rod) -> dict[str, tuple[object, str, str]]:
    """The properties of one robot recorded in workspace.nc: name -> (value, units, long_name).

    A global attribute when every robot of the study has the same value; else a data variable
    on the robot axes.
    """
    section = rod.modules[0].section
    return {
        "length": (rod.length, "m", "length of the robot"),
        "elements": (rod.elements, "1", "elements of the rod"),
        "constitutive": (rod.constitutive, "", "constitutive law"),
        "actuation": (rod.actuation, "", "actuation law"),
        "bending_stiffness": (float(section.bend_twist[0]), "N m2", "bending stiffness EI"),
        "torsion_stiffness": (float(section.bend_twist[2]), "N m2", "torsion stiffness GJ"),
        "axial_stiffness": (float(section.shear_stretch[2]), "N", "axial stiffness EA"),
        "shear_stiffness": (float(section.shear_stretch[0]), "N", "shear stiffness"),
        "linear_density": (float(section.linear_density), "kg m-1", "mass per unit length"),
        "chamber_area": (float(section.chamber_area), "m2", "bore area of one chamber"),
        "chamber_offset": (
            float(np.linalg.norm(section.chamber_positions[0])),
            "m",
            "chamber axis to robot axis",
        ),
        "bending_gain": (section.bending_gain, "1", "actuation gain on the chamber moment"),
        "axial_gain": (section.axial_gain, "1", "actuation gain on the chamber stretch force"),
    }


def _on_grid(array: np.ndarray, dims: tuple[str, ...], grid: tuple[str, ...]) -> np.ndarray:
    """An array on ``dims`` (+ trailing dims) broadcast to the grid's dims in their order."""
    lead = len(dims)
    order = sorted(range(lead), key=lambda k: grid.index(dims[k]))
    moved = array.transpose([*order, *range(lead, array.ndim)])
    shape = [1] * len(grid)
    for k in order:
        shape[grid.index(dims[k])] = array.shape[k]
    return moved.reshape((*shape, *array.shape[lead:]))


def _converted_coordinate(axis, areas, robot_dims, grid) -> dict[str, Field]:
    """The other unit of a chamber axis, p = F / A: the study's ``chamber_pressure`` for
    ``Fc``, ``pressure<k>`` for ``Fc<k>``, ``Fc<k>``... force for ``pressure<k>``."""
    number, kind = axis.chamber
    if kind == "force":
        name = "chamber_pressure" if axis.name == "Fc" else f"pressure{number}"
        meaning = f"pressure of chamber {number}, {axis.name} / chamber_area"
        units = "Pa"
    else:
        name, meaning, units = f"force{number}", f"force of chamber {number}, p * chamber_area", "N"
    area_dims = tuple(d for d in grid if d in robot_dims)
    if len({float(a) for a in np.ravel(areas)}) <= 1:
        area = float(np.ravel(areas)[0])
        values = chamber_pressure(axis.values, area) if kind == "force" else axis.values * area
        return {name: Field((axis.name,), values, {"long_name": meaning, "units": units})}
    order = [robot_dims.index(d) for d in area_dims]
    area = np.transpose(areas, order)[..., None]
    values = chamber_pressure(axis.values, area) if kind == "force" else axis.values * area
    return {name: Field((*area_dims, axis.name), values, {"long_name": meaning, "units": units})}


def _protocol(chambers, robot_dims) -> str:
    """The loading protocol in one sentence (workspace.nc's ``loading_protocol``)."""
    if [a.name for a in chambers] == ["Fc"] and not robot_dims:
        return (
            "quasi-static from the unloaded straight rod: Fc raised at Fe = 0 through the "
            "grid's Fc values, then Fe raised from 0 through the grid's Fe values at that Fc; "
            "on loss of stability the path continues on a stable branch"
        )
    names = ", ".join(a.name for a in chambers) or "no chamber"
    robots_part = f" for each robot ({', '.join(robot_dims)}) on its own" if robot_dims else ""
    return (
        f"quasi-static from the unloaded straight rod{robots_part}: the chambers ({names}) "
        "pressurised at Fe = 0 along a snake path through their grid (each state a neighbour "
        "of the last), then Fe raised from 0 through the grid's Fe values at each chamber "
        "state; on loss of stability the path continues on a stable branch"
    )
