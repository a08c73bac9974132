"""Is off-screen OpenGL available? Asked in a subprocess, because VTK's ``Render()`` segfaults
when no GL library can be loaded at all.

The probe opens a 16 x 16 off-screen window, renders once and reports the window class VTK
chose. Without a display, ``VTK_DEFAULT_OPENGL_WINDOW`` is set to ``vtkEGLRenderWindow``
(in this process, so the render code and the probe agree) to skip VTK's attempt at X.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys

from ..errors import FisxError

HINT = ("install Mesa's EGL and software OpenGL (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 "
        "libgl1-mesa-dri) and, with no display, set VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow")

CODE = """
import vtkmodules.vtkRenderingOpenGL2
from vtkmodules.vtkRenderingCore import vtkRenderWindow, vtkRenderer
w = vtkRenderWindow()
w.SetOffScreenRendering(1)
w.SetSize(16, 16)
w.AddRenderer(vtkRenderer())
w.Render()
if not w.SupportsOpenGL():
    raise SystemExit("the OpenGL context VTK got does not support the OpenGL 3.2 VTK needs")
print(type(w).__name__)
"""

_cached = None


class NoGLError(FisxError):
    """No off-screen OpenGL: rendering cannot run on this machine (exit code 1)."""


def prefer_egl():
    """With no X display, go straight to EGL (VTK would try X first)."""
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


def probe(timeout=60.0):
    """``(ok, text)``: the render window class VTK uses, or why off-screen rendering fails and
    what to install. Cached for the process."""
    global _cached
    if _cached is None:
        _cached = _run(timeout)
    return _cached


def _run(timeout):
    prefer_egl()
    try:
        r = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return False, f"cannot render off-screen: the OpenGL probe hung for {timeout:g} s; {HINT}"
    if r.returncode == 0:
        return True, r.stdout.strip().splitlines()[-1]
    if r.returncode < 0:
        why = f"the OpenGL probe crashed ({signal.Signals(-r.returncode).name}), as VTK does when no GL library loads"
    else:
        lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
        why = f"the OpenGL probe failed ({lines[-1].strip() if lines else f'exit status {r.returncode}'})"
    return False, f"cannot render off-screen: {why}; {HINT}"


def require():
    """Raise :class:`NoGLError` with the probe's message unless off-screen rendering works."""
    ok, text = probe()
    if not ok:
        raise NoGLError(text)
    return text
