"""Bands: the rod-vs-FEM difference at each point with its spread over uncertain FEM inputs.

``[fem.bands] inputs`` maps dotted config keys to ``[low, high]`` (e.g. the hoop modulus, the
silicone's Poisson ratio, ring or fibre parameters); ``design`` picks the variants: each input
at its low and its high value with the others nominal (``one-at-a-time``, 2k variants) or every
combination of the levels (``two-level``, 2^k); each of ``mesh_sizes`` is one more variant.
For every variant the FEM is solved again at the validation points (one warm-started chain,
no records, no .vtu) and, when ``[fem.identify]`` is on, the rod is identified again from that
FEM. The rod of the geometry-derived comparison is the study's own in every variant: the inputs
describe what is uncertain about the 3D module, not the rod.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from femcheck.solver import mkl_threads
from pipelines.config import Config, config_from_json
from pipelines.errors import UserError
from pipelines.files.meshcache import study_mesh
from pipelines.validate.fem import solve_points
from pipelines.validate.module import fem_geometry
from pipelines.validate.points import half_model_applies, solve_chains
from pipelines.validate.probes import run_identification
from pipelines.validate.rods import percent_of_length, rod_tip_errors


@dataclass(frozen=True)
class Variant:
    """One variant: its label and the config keys it sets."""

    label: str
    values: dict[str, float]


def _set(data: dict, key: str, value: float) -> None:
    node = data
    *parents, last = key.split(".")
    for part in parents:
        node = node.get(part) if isinstance(node, dict) else None
    if not isinstance(node, dict) or last not in node or isinstance(node[last], bool) or \
            not isinstance(node[last], int | float):
        raise UserError("fem.bands.inputs", key, "a dotted key of a number in this config "
                        "(e.g. fem.hoop_modulus, robot.material.poisson_ratio)")
    node[last] = type(node[last])(value) if isinstance(node[last], int) else float(value)


def variant_config(config: Config, variant: Variant) -> Config:
    """``config`` with the variant's keys set, bands off and no .vtu files.

    Raises
    ------
    UserError
        A key that is not a number of the config, or a value the config refuses.
    """
    data = json.loads(config.to_json())
    for key, value in variant.values.items():
        _set(data, key, value)
    data["fem"]["bands"]["enabled"] = False
    data["fem"]["write_vtu"] = False
    try:
        return config_from_json(json.dumps(data))
    except UserError as error:
        raise UserError("fem.bands.inputs", variant.label,
                        f"values the config accepts ({error})") from None


def variants(config: Config) -> list[Variant]:
    """The variants of ``[fem.bands]`` (module docstring), in a fixed order.

    Examples
    --------
    >>> from pipelines.config import parse_config
    >>> config = parse_config({"fem": {"bands": {"inputs": {"fem.hoop_modulus": [1e7, 5e7]},
    ...                                          "mesh_sizes": [0.004]}}})
    >>> [v.label for v in variants(config)]
    ['fem.hoop_modulus=1e+07', 'fem.hoop_modulus=5e+07', 'fem.mesh_size=0.004']
    """
    bands = config.fem.bands
    out = []
    if bands.design == "one-at-a-time":
        for key, levels in bands.inputs.items():
            out.extend(Variant(f"{key}={value:g}", {key: value}) for value in levels)
    else:
        keys = list(bands.inputs)
        for combination in itertools.product(*(bands.inputs[k] for k in keys)):
            values = dict(zip(keys, combination, strict=True))
            out.append(Variant(",".join(f"{k}={v:g}" for k, v in values.items()), values))
    out.extend(Variant(f"fem.mesh_size={h:g}", {"fem.mesh_size": h}) for h in bands.mesh_sizes)
    return out


def _run_variant(config: Config, points: np.ndarray, rods, out_dir: Path) -> dict[str, np.ndarray]:
    """The FEM of one variant at ``points``: its tips and each rod's error [% of L]."""
    geometry = fem_geometry(config)
    half = half_model_applies(config, points)
    mesh = study_mesh(config.fem, geometry, half=half, out_dir=out_dir)
    order = [k for chain in solve_chains(config, points) for k in chain]
    solutions, _, problem = solve_points(config, geometry, mesh, points, out_dir, None, None,
                                          order)
    fem = np.array([s.tip_displacement for s in solutions])
    converged = np.array([s.converged for s in solutions])
    out = {"fem_u": fem, "converged": converged,
           "error": percent_of_length(rod_tip_errors(rods, fem)[1], geometry.length),
           "identified_error": np.full(len(points), np.nan),
           "gain_law_error": np.full(len(points), np.nan)}
    if config.fem.identify.enabled and problem is not None:
        run = run_identification(config, problem, points, fem, converged)
        for key, tips in (("identified_error", run.tips), ("gain_law_error", run.law_tips)):
            out[key] = percent_of_length(rod_tip_errors(tips, fem)[1], geometry.length)
    return out


def with_bands(dataset: xr.Dataset, config: Config, points: np.ndarray, rods,
               out_dir: Path) -> xr.Dataset:
    """``dataset`` with the bands of ``[fem.bands]`` (docs/CONTRACTS.md, validation.nc)."""
    chosen = variants(config)
    configs = [variant_config(config, v) for v in chosen]  # every key checked before solving
    runs = []
    with mkl_threads(config.fem.solver_threads):
        for variant, variant_cfg in zip(chosen, configs, strict=True):
            print(f"validate: band variant {variant.label}", flush=True)
            runs.append(_run_variant(variant_cfg, points, rods, out_dir))
    out = dataset.copy()
    out = out.assign_coords(variant=("variant", np.array([v.label for v in chosen],
                                                         dtype=object)))
    ok = np.array([r["converged"] for r in runs])
    for name, key, long_name in (
            ("tip_error_percent_length", "error", "geometry-derived rod"),
            ("identified_tip_error_percent_length", "identified_error", "FEM-identified rod"),
            ("gain_law_tip_error_percent_length", "gain_law_error",
             "FEM-identified rod with the FEM's gain law")):
        if name not in out:
            continue
        values = np.where(ok, np.array([r[key] for r in runs]), np.nan)
        out[f"band_{name}"] = (("variant", "point"), values, {
            "long_name": f"{long_name}: tip error of each band variant (NaN: not converged)",
            "units": "%"})
        every = np.vstack([out[name].values[None], values])
        for side, pick in (("low", np.nanmin), ("high", np.nanmax)):
            out[f"{name}_{side}"] = ("point", pick(every, axis=0), {
                "long_name": f"{long_name}: {'smallest' if side == 'low' else 'largest'} tip "
                             "error over the nominal FEM and the converged band variants",
                "units": "%"})
    for k, axis in enumerate("xyz"):
        out[f"band_fem_u{axis}"] = (("variant", "point"),
                                    np.array([r["fem_u"][:, k] for r in runs]),
                                    {"long_name": f"FEM tip {axis} displacement of each band "
                                                  "variant", "units": "m"})
    out["band_converged"] = (("variant", "point"), ok.astype(np.int8),
                             {"long_name": "1 if the variant's FEM reached full load",
                              "units": "1"})
    out.attrs["band_design"] = config.fem.bands.design
    out.attrs["band_inputs"] = json.dumps({**{k: list(v) for k, v in
                                              config.fem.bands.inputs.items()},
                                           "fem.mesh_size": config.fem.bands.mesh_sizes})
    return out
