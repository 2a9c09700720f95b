"""``softreach run``: sweep -> validate -> fit -> report, each stage cached by its inputs.

A stage reruns only when the hash of what it depends on changed (or its output is missing):
the sweep depends on the robot, load, sweep and solver sections; validation on those and the
FEM section; the fit on the sweep and the fit section; the report on all of them. Hashes are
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
from pipelines.stages import (
    FIT,
    VALIDATION,
    WORKSPACE,
    fit_stage,
    report_stage,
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
    """The stage hashes of one run folder."""

    def __init__(self, run_dir: Path) -> None:
        self.path = run_dir / CACHE
        self.keys: dict[str, str] = json.loads(self.path.read_text()) if self.path.is_file() else {}

    def run(self, name: str, key: str, outputs: list[Path], action: Callable[[], Any]) -> bool:
        """Run ``action`` unless ``key`` matches the stored one and all ``outputs`` exist.

        Returns whether the stage ran.
        """
        if self.keys.get(name) == key and all(p.exists() for p in outputs):
            print(f"{name} stage: up to date (inputs unchanged)")
            return False
        self.keys.pop(name, None)
        start = time.perf_counter()
        action()
        print(f"{name} stage: done in {time.perf_counter() - start:.1f} s")
        self.keys[name] = key
        with atomic_path(self.path) as tmp:
            tmp.write_text(json.dumps(self.keys, indent=1))
        return True


def run_all(
    config: Config, out: Path, *, quick: bool = False, scheduler: str | None = None
) -> Path:
    """Run every stage of the study into ``out``; returns the report's index.html."""
    if quick:
        config = quick_config(config)
    cfg = config.model_dump(mode="json")
    cache = StageCache(out)
    sweep_key = _digest("sweep", cfg["robot"], cfg["load"], cfg["sweep"], cfg["solver"])
    cache.run("sweep", sweep_key, [out / WORKSPACE], lambda: sweep_stage(config, out, scheduler))
    keys = [sweep_key]
    if config.fem.enabled:
        validate_key = _digest("validate", sweep_key, cfg["fem"])
        cache.run("validate", validate_key, [out / VALIDATION], lambda: validate_stage(config, out))
        keys.append(validate_key)
    elif (out / VALIDATION).exists():
        # a validation from another configuration must not be reported against this one
        (out / VALIDATION).unlink()
    fit_key = _digest("fit", sweep_key, cfg["fit"])
    cache.run(
        "fit",
        fit_key,
        [out / FIT],
        lambda: fit_stage(
            out / WORKSPACE, out, order=config.fit.order, max_order=config.fit.max_order
        ),
    )
    keys.append(fit_key)
    index = out / "report" / "index.html"
    cache.run("report", _digest("report", *keys), [index], lambda: report_stage(out))
    return index
