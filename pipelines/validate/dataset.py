"""The content of ``validation.nc`` (schema in docs/CONTRACTS.md): the FEM against the rods
at every point, how each solve went, the identified rod and its gain law, the model's facts."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import xarray as xr

from femcheck import geometry_fields
from pipelines.config import Config
from pipelines.validate.identify import geometric_parameters
from pipelines.validate.points import chamber_pressures_at
from pipelines.validate.rods import percent_of_length, rod_tip_errors
from pipelines.version import __version__

#: The one meaning of Fc in the rod and in the FEM (validation.nc attribute).
CHAMBER_FORCE_DEFINITION = (
    "Fc = p * pi * r_i^2: the chamber pressure times the undeformed bore area. The rod takes Fc "
    "(moment Fc a, and Fc/EA with moment+axial); the FEM applies the pressure p = Fc / (pi "
    "r_i^2) as a follower load; chamber_force_carried is what that pressure pushes on the "
    "deformed end face")


def validation_dataset(config, geometry, points, rods, solutions, half, mesh,
                       solver_name: str) -> xr.Dataset:
    """validation.nc's content (schema in docs/CONTRACTS.md): the FEM's and the study's rod's
    tips at every point, their difference, and how each FEM solve went."""
    def var(values, long_name, units, dtype=float):
        return ("point", np.asarray(values, dtype=dtype),
                {"long_name": long_name, "units": units})

    fem_position = np.array([s.tip_position for s in solutions])
    fem_displacement = np.array([s.tip_displacement for s in solutions])
    rod_position = np.array([r.position for r in rods])
    rod_displacement = np.array([r.displacement for r in rods])
    chamber_pressure = [chamber_pressures_at(config, fc)[0] for _, fc in points]
    error = rod_tip_errors(rods, fem_displacement)[1]
    reasons = ["; ".join(text for text in (s.reason, "" if r.converged else
                                           "rod case did not converge") if text)
               for s, r in zip(solutions, rods, strict=True)]
    data = {
        "Fe": var(points[:, 0], "tip load along [load] direction", "N"),
        "Fc": var(points[:, 1], "force of chamber 1", "N"),
        "pressure": var(chamber_pressure, "pressure of chamber 1, Fc / (pi r_i^2)", "Pa"),
    }
    for k, axis in enumerate("xyz"):
        data[f"fem_{axis}"] = var(fem_position[:, k], f"FEM tip-face centre {axis}", "m")
        data[f"rod_{axis}"] = var(rod_position[:, k], f"rod tip {axis}", "m")
    for k, axis in enumerate("xyz"):
        data[f"fem_u{axis}"] = var(fem_displacement[:, k], f"FEM tip {axis} displacement", "m")
        data[f"rod_u{axis}"] = var(rod_displacement[:, k], f"rod tip {axis} displacement", "m")
    for k, axis in enumerate("xyz"):
        data[f"diff_{axis}"] = var(fem_position[:, k] - rod_position[:, k],
                                   f"FEM minus rod tip {axis}", "m")
    data["tip_error"] = var(error, "norm of FEM minus rod tip displacement", "m")
    data["tip_error_percent_length"] = var(percent_of_length(error, geometry.length),
                                           "tip error in percent of the module length", "%")
    data["dofs"] = var([s.dofs for s in solutions], "FEM free unknowns", "1", np.int64)
    data["newton_iterations"] = var([s.newton_iterations for s in solutions],
                                    "Newton iterations (linear solves)", "1", np.int64)
    data["load_steps"] = var([s.load_steps for s in solutions], "accepted load steps", "1",
                             np.int64)
    data["wall_time"] = var([s.wall_time for s in solutions], "FEM wall time of the point", "s")
    data["converged"] = var([s.converged for s in solutions], "1 if the full load was reached",
                            "1", np.int8)
    data["load_fraction"] = var([s.load_fraction for s in solutions],
                                "reached fraction of the path to the point's load", "1")
    data["max_principal_stretch"] = var([s.max_stretch for s in solutions],
                                        "largest element principal stretch reached", "1")
    data["chamber_force_carried"] = var(
        [s.chamber_force_carried for s in solutions],
        "chamber 1: pressure times the deformed area of the face closing its free end", "N")
    data["chamber_volume_ratio"] = var([s.chamber_volume_ratio for s in solutions],
                                       "chamber 1: deformed over undeformed volume", "1")
    data["reason"] = ("point", np.array(reasons, dtype=object),
                      {"long_name": "why the point stopped short ('' if ok)", "units": ""})
    data["vtu_file"] = ("point", np.array([s.vtu for s in solutions], dtype=object),
                        {"long_name": "deformed mesh of the point, relative to the run folder "
                         "('' if none)", "units": ""})
    attrs = {
        "title": config.title,
        "config": config.to_json(),
        "softreach_version": __version__,
        "mesh_size": config.fem.mesh_size,
        # the sizes used on the chamber walls and at the re-entrant edges (mesh_size if unset)
        "chamber_mesh_size": config.fem.chamber_mesh_size or config.fem.mesh_size,
        "corner_mesh_size": config.fem.corner_mesh_size or config.fem.mesh_size,
        "mesh_tetrahedra": int(mesh.t.shape[1]),
        "mesh_vertices": int(mesh.p.shape[1]),
        "half_model": int(half),
        "material_model": config.fem.material_model,
        "hoop_modulus": config.fem.hoop_modulus,
        "linear_solver": solver_name,
        "chamber_force_definition": CHAMBER_FORCE_DEFINITION,
        "fem_geometry": json.dumps(geometry_fields(geometry)),
        "rod_stiffness": "config [robot.stiffness]" if config.robot.stiffness is not None
        else "derived from [robot.material] and [robot.chambers]",
        "length": geometry.length,
        "vtu_files": json.dumps([s.vtu for s in solutions if s.vtu]),
        "units_note": "SI units: m, N, Pa, kg, s",
    }
    return xr.Dataset(data, coords={"point": np.arange(len(points))}, attrs=attrs)


def _rod_tip_variables(out: xr.Dataset, prefix: str, label: str, tips: list,
                       length: float) -> None:
    """Add ``{prefix}_rod_u[xyz]``, ``{prefix}_tip_error`` [m] and
    ``{prefix}_tip_error_percent_length`` [%] of a rod's ``tips`` against the FEM of ``out``."""
    shown, error = rod_tip_errors(
        tips, np.column_stack([out[f"fem_u{a}"].values for a in "xyz"]))
    for k, axis in enumerate("xyz"):
        out[f"{prefix}_rod_u{axis}"] = ("point", shown[:, k], {
            "long_name": f"{label}: tip {axis} displacement", "units": "m"})
    out[f"{prefix}_tip_error"] = ("point", error, {
        "long_name": f"norm of FEM minus {label} tip displacement", "units": "m"})
    out[f"{prefix}_tip_error_percent_length"] = ("point", percent_of_length(error, length), {
        "long_name": f"{label}: tip error in percent of the module length", "units": "%"})


def with_identified(dataset: xr.Dataset, run, length: float, config: Config) -> xr.Dataset:
    """``dataset`` with the FEM-identified rod (:mod:`pipelines.validate.probes`) added: its
    tip displacements and error at every point, its values, probes and the FEM's responses;
    then the same for that rod with the FEM's gain law, with the law and its nodes."""
    out = dataset.copy()
    _rod_tip_variables(out, "identified", "FEM-identified rod", run.tips, length)
    _rod_tip_variables(out, "gain_law", "FEM-identified rod with the FEM's gain law",
                       run.law_tips, length)
    nodes = np.zeros(out.sizes["point"], dtype=np.int8) if run.law_nodes is None \
        else run.law_nodes.astype(np.int8)
    out["gain_law_node"] = ("point", nodes, {
        "long_name": "1 where this point (Fe = 0, Fc > 0) set a node of the gain law: the rod "
                     "matches the FEM's x and z there by construction", "units": "1"})
    gains = np.array([run.law.at(float(fc)) for fc in out["Fc"].values]) \
        if run.law is not None else np.full((out.sizes["point"], 2), np.nan)
    for k, name in enumerate(("bending_gain", "axial_gain")):
        out[f"gain_law_{name}"] = ("point", gains[:, k], {
            "long_name": f"the gain law's {name.replace('_', ' ')} at this point's Fc",
            "units": "1"})
    parameters = None if run.identified is None else run.identified.parameters
    out.attrs.update({
        "identified_rod": json.dumps({} if parameters is None else parameters.with_units()),
        "geometric_rod": json.dumps(geometric_parameters(config).with_units()),
        "identification_probes": json.dumps({
            name: {"value": value, "units": "N"} for name, value in
            dataclasses.asdict(run.probes).items()}),
        "identification_responses": json.dumps({} if run.responses is None else {
            name: {"value": value, "units": "rad" if name.endswith("rotation") else "m"}
            for name, value in dataclasses.asdict(run.responses).items()}),
        "identification_newton_iterations": run.newton_iterations,
        "identification_wall_time": run.wall_time,
        "identification_fixed_point_iterations": 0 if run.identified is None
        else run.identified.iterations,
        "identification_response_mismatch": np.nan if run.identified is None
        else run.identified.response_mismatch,
        "identification_failure": run.failure,
        "identified_rod_note": "a uniform rod (moment+axial actuation) whose small-load tip "
        "responses equal the FEM's (pipelines.validate.identify); the validation points are "
        "not used",
        "gain_law": json.dumps({} if run.law is None else run.law.with_units()),
        "gain_law_failure": run.failure or run.law_failure,
        "gain_law_note": "the identified rod with gains that vary with Fc: at each node the "
        "gains with which it reaches the FEM tip under that chamber force alone (Fe = 0), the "
        "small-load gains at Fc = 0, linear in between, held beyond the last node "
        "(pipelines.validate.identify.GainLaw); gain_law_node marks the points that set a node",
    })
    return out
