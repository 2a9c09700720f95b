"""The record of what each stage of a run folder last produced: ``DIR/.cache/stages.json``.

A stage is up to date only when the key of its inputs matches the recorded one AND every output
is there with the digest it was written with (:func:`pipelines.files.runfolder.digest`); a
changed key reruns the stage and says so, a missing, truncated or edited output reruns it
with a one-line warning, and an
unreadable record reruns every stage. Use it with the run folder held
(:func:`pipelines.files.runfolder.claim`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pipelines.files.atomic import atomic_path
from pipelines.files.names import CACHE_DIR, STAGE_RECORD
from pipelines.files.runfolder import digest


class StageCache:
    """What each stage of one run folder last produced: its input key and its outputs' digests.

    ``DIR/.cache/stages.json`` holds ``{"stages": {name: {"key": ..., "outputs": {file:
    {"sha256", "size"}}}}}``. A stage is up to date only when its key matches AND every output
    is there with the digest it was written with; a damaged file is a warning and a full rerun.
    """

    VERSION = 2

    def __init__(self, run_dir: Path, *, quiet: bool = False) -> None:
        self.run_dir = run_dir
        self.quiet = quiet
        self.path = run_dir / CACHE_DIR / STAGE_RECORD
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
            self._say(f"warning: {self.path} is unreadable ({error}); every stage reruns")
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

    def run(
        self,
        name: str,
        key: str,
        outputs: list[Path] | Callable[[], list[Path]],
        action: Callable[[], Any],
    ) -> bool:
        """Run ``action`` unless ``key`` matches the stored one and the stage's outputs are the
        files it wrote. Returns whether the stage ran.

        ``outputs`` are the files the stage writes; a stage whose files depend on what it
        finds passes a callable that names them once ``action`` has run (its recorded files
        are then the ones verified).
        """
        record = self.stages.get(name)
        if record is not None and record["key"] == key:
            expected = outputs if isinstance(outputs, list) else [
                self.run_dir / file for file in record["outputs"]]
            why = self._changed(record, expected)
            if why is None:
                self._say(f"{name} stage: up to date (inputs unchanged, outputs verified)")
                return False
            self._say(f"warning: {name} stage reruns: {why}")
        elif record is not None:
            self._say(f"{name} stage reruns: its inputs changed since it last ran here")
        if self.stages.pop(name, None) is not None:  # its old outputs are no longer vouched for
            self._write()
        start = time.perf_counter()
        action()
        self._say(f"{name} stage: done in {time.perf_counter() - start:.1f} s")
        written = outputs if isinstance(outputs, list) else outputs()
        self.stages[name] = {
            "key": key,
            "outputs": {p.relative_to(self.run_dir).as_posix(): digest(p) for p in written},
        }
        self._write()
        return True

    def _say(self, line: str) -> None:
        if not self.quiet:
            print(line)

    def _write(self) -> None:
        with atomic_path(self.path) as tmp:
            tmp.write_text(
                json.dumps({"version": self.VERSION, "stages": self.stages}, indent=1)
            )

    def output_digests(self, name: str) -> dict[str, Any]:
        """The recorded digests of a stage's outputs (inputs of the stages after it)."""
        return self.stages.get(name, {}).get("outputs", {})
