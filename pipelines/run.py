"""``softreach run``: sweep -> validate -> fit -> report, each stage cached by its inputs.

A stage reruns when the hash of what it depends on changed, or when its outputs are not the
files it wrote (missing, truncated, edited): the sweep depends on the robot, load, sweep and
solver sections; validation on those, the FEM section and the workspace it reads; the fit on
the workspace and the fit section; the report on all of them. Keys and output digests are
kept in ``DIR/.cache/stages.json``.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pipelines.atomic import atomic_path
from pipelines.config import Config
from pipelines.runfolder import claim, digest
from pipelines.stages import (
    FIT,
    VALIDATION,
    WORKSPACE,
    fem_checkable,
    fit_stage,
    report_stage,
    stage_key,
    sweep_outputs,
    sweep_stage,
    validate_stage,
)
from pipelines.version import __version__

CACHE = Path(".cache") / "stages.json"


def _digest(*parts: Any) -> str:
    text = json.dumps([__version__, *parts], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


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


class StageCache:
    """What each stage of one run folder last produced: its input key and its outputs' digests.

    ``DIR/.cache/stages.json`` holds ``{"stages": {name: {"key": ..., "outputs": {file:
    {"sha256", "size"}}}}}``. A stage is up to date only when its key matches AND every output
    is there with the digest it was written with; a damaged file is a warning and a full rerun.
    """

    VERSION = 2

    def __init__(self, run_dir: Path) -> None:
        self.run_dir = run_dir
        self.path = run_dir / CACHE
        self.stages: dict[str, dict[str, Any]] = self._read()

    def _read(self) -> dict[str, dict[str, Any]]:
        if not self.path.is_file():
            return {}
        try:
            data = json.loads(self.path.read_text())
            stages = data["stages"] if data.get("version") == self.VERSION else None
            if not isinstance(stages, dict):
                raise ValueError("not a stage record of this softreach")
            for record in stages.values():
                if not isinstance(record.get("key"), str) or not isinstance(
                    record.get("outputs"), dict
                ):
                    raise ValueError("a stage entry without key and outputs")
            return stages
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as error:
            print(f"warning: {self.path} is unreadable ({error}); every stage reruns")
            return {}

    def _changed(self, record: dict[str, Any], outputs: list[Path]) -> str | None:
        """Why the recorded outputs are not the files on disk (None: they are)."""
        for path in outputs:
            name = path.relative_to(self.run_dir).as_posix()
            if not path.is_file():
                return f"{name} is missing"
            if record["outputs"].get(name) != digest(path):
                return f"{name} changed since this stage wrote it"
        return None

    def run(self, name: str, key: str, outputs: list[Path], action: Callable[[], Any]) -> bool:
        """Run ``action`` unless ``key`` matches the stored one and all ``outputs`` are the
        files this stage wrote. Returns whether the stage ran."""
        record = self.stages.get(name)
        if record is not None and record["key"] == key:
            why = self._changed(record, outputs)
            if why is None:
                print(f"{name} stage: up to date (inputs unchanged, outputs verified)")
                return False
            print(f"warning: {name} stage reruns: {why}")
        self.stages.pop(name, None)
        self._write()
        start = time.perf_counter()
        action()
        print(f"{name} stage: done in {time.perf_counter() - start:.1f} s")
        self.stages[name] = {
            "key": key,
            "outputs": {p.relative_to(self.run_dir).as_posix(): digest(p) for p in outputs},
        }
        self._write()
        return True

    def _write(self) -> None:
        with atomic_path(self.path) as tmp:
            tmp.write_text(
                json.dumps({"version": self.VERSION, "stages": self.stages}, indent=1)
            )

    def output_digests(self, name: str) -> dict[str, Any]:
        """The recorded digests of a stage's outputs (inputs of the stages after it)."""
        return self.stages.get(name, {}).get("outputs", {})


def run_all(
    config: Config, out: Path, *, quick: bool = False, scheduler: str | None = None
) -> Path:
    """Run every stage of the study into ``out``; returns the report's index.html.

    Holds the run folder for the whole run (:func:`pipelines.runfolder.claim`). Each stage's
    key is its config sections plus the digests of the files it reads, so a changed upstream
    file reruns everything below it.
    """
    if quick:
        config = quick_config(config)
    cfg = config.model_dump(mode="json")
    with claim(out):
        cache = StageCache(out)
        sweep_key = stage_key("sweep", config)
        cache.run(
            "sweep",
            sweep_key,
            sweep_outputs(config, out),
            lambda: sweep_stage(config, out, scheduler),
        )
        workspace = cache.output_digests("sweep")
        keys = [sweep_key]
        if config.fem.enabled and not fem_checkable(config):
            print("validate stage: skipped (the FEM check is for studies over Fe and Fc only)")
        if config.fem.enabled and fem_checkable(config):
            validate_key = _digest("validate", stage_key("validate", config), workspace)
            cache.run(
                "validate", validate_key, [out / VALIDATION], lambda: validate_stage(config, out)
            )
            keys.append(validate_key)
        elif (out / VALIDATION).exists():
            # a validation from another configuration must not be reported against this one
            (out / VALIDATION).unlink()
        fit_key = _digest("fit", cfg["fit"], workspace)
        cache.run(
            "fit",
            fit_key,
            [out / FIT],
            lambda: fit_stage(
                out / WORKSPACE,
                out,
                order=config.fit.order,
                max_order=config.fit.max_order,
                inputs=config.fit_inputs(),
            ),
        )
        keys.append(fit_key)
        upstream = {name: cache.output_digests(name) for name in ("sweep", "validate", "fit")}
        index = out / "report" / "index.html"
        cache.run("report", _digest("report", keys, upstream), [index], lambda: report_stage(out))
    return index
