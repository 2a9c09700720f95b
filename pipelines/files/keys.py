"""What each stage's results depend on, as one SHA-256 key per stage.

A key covers the softreach version, the stage's name and record format, and the config
sections of :data:`STAGE_SECTIONS` (never ``[execution]``: results do not depend on where or
how the work was cut). Files a stage reads enter its key through their digests
(:func:`digest_key`), so a changed upstream file reruns everything below it.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from pipelines.version import __version__

#: The config sections that decide the rod a workspace was swept with: a validation compares
#: the FEM with the rod of exactly these.
ROD_SECTIONS = ("robot", "load", "solver")
#: The config sections each stage's results depend on.
STAGE_SECTIONS = {
    "sweep": ("robot", "load", "sweep", "solver", "uncertainty"),
    "validate": ("robot", "load", "sweep", "solver", "fem"),
    "fit": ("fit",),
    "simulate": ("robot", "load", "solver", "simulate"),
    "predict": ("robot", "load", "solver"),
    "calibrate": ("robot", "load", "sweep", "solver"),
}
#: Bumped when what a stage keeps between runs for the same inputs changes (its task or point
#: records): older records are then not reused.
RECORD_FORMAT = {"sweep": 2, "validate": 2, "calibrate": 1, "simulate": 1}


def stage_key(stage: str, config: Any) -> str:
    """SHA-256 (hex) of what ``stage``'s results depend on in ``config`` (a
    :class:`pipelines.config.Config`): the version, the stage, its record format and its
    sections (:data:`STAGE_SECTIONS`).

    Examples
    --------
    >>> from pipelines.config import default_config, parse_config
    >>> default = default_config()
    >>> other_workers = parse_config({"execution": {"workers": 2}})
    >>> stage_key("sweep", default) == stage_key("sweep", other_workers)
    True
    >>> stage_key("sweep", default) == stage_key("validate", default)
    False
    """
    data = config.model_dump(mode="json")
    parts = [__version__, stage, RECORD_FORMAT.get(stage, 0),
             *(data[name] for name in STAGE_SECTIONS[stage])]
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()


def digest_key(*parts: Any) -> str:
    """SHA-256 (hex) of ``parts`` (JSON-able: keys, file digests, options) and the version.

    Examples
    --------
    >>> digest_key("fit", {"order": 3}) == digest_key("fit", {"order": 3})
    True
    """
    text = json.dumps([__version__, *parts], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()
