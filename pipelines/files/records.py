"""Records of a stage's finished pieces of work (tasks, points), kept so that a killed stage
resumes where it stopped: one ``.npz`` file each (plain arrays, no pickle), written whole or
not at all, in a folder the stage owns for one key of its inputs."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from pipelines.files.atomic import atomic_path


class RecordFolder:
    """The records ``<folder>/<prefix><index>.npz`` of one stage run.

    Parameters
    ----------
    folder : Path
        Where the records live (created on the first save).
    prefix : str
        File name before the index, e.g. ``"paths_"``.
    digits : int
        Width of the zero-padded index.

    Examples
    --------
    >>> import tempfile
    >>> records = RecordFolder(Path(tempfile.mkdtemp()) / "r", "point_", digits=2)
    >>> records.save(3, {"tip": np.array([1.0, 2.0])})
    >>> records.path(3).name, records.load(3)["tip"].tolist(), records.load(4)
    ('point_03.npz', [1.0, 2.0], None)
    """

    def __init__(self, folder: Path, prefix: str, *, digits: int) -> None:
        self.folder, self.prefix, self.digits = Path(folder), prefix, digits

    def path(self, index: int) -> Path:
        """The file of record ``index``."""
        return self.folder / f"{self.prefix}{index:0{self.digits}d}.npz"

    def save(self, index: int, arrays: dict[str, np.ndarray]) -> None:
        """Keep record ``index``, whole or not at all."""
        with atomic_path(self.path(index)) as tmp, tmp.open("wb") as handle:
            np.savez(handle, **arrays)

    def load(self, index: int) -> dict[str, np.ndarray] | None:
        """Record ``index``'s arrays, or None when it is missing or cannot be read whole."""
        path = self.path(index)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as stored:
                return {name: stored[name] for name in stored.files}
        except Exception:  # noqa: BLE001 - a damaged record of any kind is done again
            return None

    def remove(self) -> None:
        """Remove the folder (the stage's result is written; the records are spent)."""
        shutil.rmtree(self.folder, ignore_errors=True)
