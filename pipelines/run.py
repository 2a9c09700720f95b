"""``softreach run``: sweep -> validate -> fit -> report, each stage cached by its inputs.

A stage reruns when the key of what it depends on changed, or when its outputs are not the
files it wrote (missing, truncated, edited): the sweep depends on the robot, load, sweep and
solver sections; validation on those, the FEM section and the workspace it reads; the fit on
the workspace and the fit section; the report on the files it reads (:mod:`pipelines.stages`).
Keys and output digests are kept in ``DIR/.cache/stages.json``.
"""

from __future__ import annotations

from pathlib import Path

from pipelines.config import Config
from pipelines.errors import Interrupted
from pipelines.files.names import FIT, REPORT_DIR, REPORT_INDEX, VALIDATION, WORKSPACE
from pipelines.files.runfolder import claim
from pipelines.files.stagerecord import StageCache
from pipelines.stages import (
    fem_checkable,
    fit_stage,
    report_stage,
    sweep_stage,
    validate_stage,
)


def quick_config(config: Config) -> Config:
    """A fast, coarse variant: grid steps doubled, 20 elements, coarse FEM with fewer points."""
    data = config.model_dump()
    for axis in ("Fe", "Fc"):
        spec = data["sweep"][axis]
        if spec.get("step"):
            spec["step"] *= 2
        elif spec.get("values"):
            spec["values"] = spec["values"][::2] + (
                [spec["values"][-1]] if len(spec["values"]) % 2 == 0 else []
            )
    if data["robot"].get("modules"):
        for module in data["robot"]["modules"]:
            module["elements"] = min(module["elements"], 20)
    else:
        data["robot"]["elements"] = min(data["robot"]["elements"], 20)
    data["fem"] = config.fem.quick().model_dump()
    return Config.model_validate(data)


def run_all(
    config: Config, out: Path, *, quick: bool = False, scheduler: str | None = None,
    report: bool = True,
) -> Path | None:
    """Run every stage of the study into ``out``; returns the report's index.html.

    Holds the run folder for the whole run (:func:`pipelines.files.runfolder.claim`). Each
    stage's key is its config sections plus the digests of the files it reads, so a changed
    upstream file reruns everything below it.

    Parameters
    ----------
    config : Config
        The study.
    out : Path
        The run folder (created if missing).
    quick : bool
        Run :func:`quick_config` instead: doubled grid steps, 20 elements, a coarse FEM.
    scheduler : str, optional
        A Dask scheduler address for the sweep (``tcp://host:8786``).
    report : bool
        Build the report (False: ``softreach run --skip report``).

    Returns
    -------
    Path or None
        ``out/report/index.html``; None without a report.
    """
    if quick:
        config = quick_config(config)
    written: list[str] = []
    try:
        with claim(out):
            cache = StageCache(out)
            sweep_stage(config, out, scheduler=scheduler, cache=cache)
            written.append(WORKSPACE)
            if config.fem.enabled and not fem_checkable(config):
                print("validate stage: skipped (the FEM check is for studies over Fe and Fc "
                      "only)")
            if config.fem.enabled and fem_checkable(config):
                validate_stage(config, out, cache=cache)
                written.append(VALIDATION)
            elif (out / VALIDATION).exists():
                # a validation from another configuration must not be reported against this one
                (out / VALIDATION).unlink()
            fit_stage(out / WORKSPACE, out, order=config.fit.order,
                      max_order=config.fit.max_order, inputs=config.fit_inputs(), cache=cache)
            written.append(FIT)
            if report:
                report_stage(out, cache=cache)
    except KeyboardInterrupt as stop:
        # say what the finished stages wrote as well as what the stopped one kept
        kept = stop.kept if isinstance(stop, Interrupted) else "the stopped stage kept nothing"
        finished = f"{', '.join(written)} written and up to date; " if written else ""
        raise Interrupted(f"{finished}{kept}") from None
    return out / REPORT_DIR / REPORT_INDEX if report else None
