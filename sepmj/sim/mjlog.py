"""MuJoCo's log: kept off the console where warnings are data."""

from __future__ import annotations


def quiet_mujoco() -> None:
    """MuJoCo warnings are counted per world and reported in the results; keep
    them off the console and out of a MUJOCO_LOG.TXT in the working directory."""
    import mujoco

    cfg = mujoco.MjLogConfig.get()
    cfg.logto_console = False
    cfg.logto_file = False
    cfg.set()
