"""Choosing a headless OpenGL backend, before MuJoCo is imported.

MuJoCo binds its GL backend at import time, so the choice is made first:
MUJOCO_GL if the user set it (only that one), else EGL and then OSMesa. Each
candidate is probed in a subprocess; if none works the error says which were
tried and which system package provides each.
"""

from __future__ import annotations

import os
import subprocess
import sys

from sepmj.core.errors import SepmjError

GL_PACKAGES = {
    "egl": "EGL: Debian packages libegl1 and libegl-mesa0 (Mesa's EGL, GPU or software)",
    "osmesa": "OSMesa: Debian package libosmesa6 (Mesa's off-screen software renderer)",
}
_PROBE = """
import warnings
warnings.simplefilter("ignore")
import mujoco
m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size="1"/></worldbody></mujoco>')
r = mujoco.Renderer(m, 16, 16)
r.update_scene(mujoco.MjData(m))
assert r.render().shape == (16, 16, 3)
r.close()
"""


def select_gl_backend() -> str:
    """Pick and export a working headless GL backend, or raise SepmjError.

    Must run before `mujoco` is imported in this process.
    """
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    candidates = [requested] if requested else ["egl", "osmesa"]
    tried = []
    for b in candidates:
        env = dict(os.environ, MUJOCO_GL=b, PYOPENGL_PLATFORM=b)
        try:
            r = subprocess.run(
                [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=120
            )
            ok, why = r.returncode == 0, (r.stderr.strip().splitlines() or ["failed"])[-1]
        except subprocess.TimeoutExpired:
            ok, why = False, "timed out"
        if ok:
            os.environ["MUJOCO_GL"] = b
            os.environ["PYOPENGL_PLATFORM"] = b
            return b
        tried.append(f"{b} ({why})")
    hints = "; ".join(GL_PACKAGES.get(b, f"{b}: not a headless backend") for b in candidates)
    raise SepmjError(
        f"no headless OpenGL backend works: tried {', '.join(tried)}. "
        f"Install one: {hints}. Or set MUJOCO_GL=egl or MUJOCO_GL=osmesa."
    )
