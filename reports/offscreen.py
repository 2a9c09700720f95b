"""PyVista, set up for off-screen rendering: the one place reports imports it.

Rendering needs no X server: without ``DISPLAY`` VTK is told to create an EGL render window
(``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow``, Mesa llvmpipe on a machine without a GPU),
and PyVista is put in off-screen mode. PyVista is imported only when a mesh is read or a render
is asked for, so importing :mod:`reports` stays cheap.
"""

from __future__ import annotations

import os
from typing import Any


def pyvista_offscreen() -> Any:
    """Import PyVista set up for off-screen rendering and return the module.

    Returns
    -------
    module
        ``pyvista`` with ``OFF_SCREEN = True``.
    """
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista

    pyvista.OFF_SCREEN = True
    return pyvista
