"""Atomic writes and the config files of campaign and sweep directories.

Light on purpose (no engine, no MuJoCo): the CLI checks a directory before it
imports the simulator.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING

from sepmj.core.errors import SepmjError

if TYPE_CHECKING:  # numpy loads when an array is saved, not when the CLI parses
    import numpy as np

# The scenario copy a campaign or sweep directory keeps.
SCENARIO_COPY = "scenario.toml"


def _replace_from(tmp: Path, path: Path, write) -> None:
    """write(tmp), then rename tmp to path; an interrupted write (Ctrl-C
    included) removes tmp, so neither a partial file nor a stray one is left."""
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """Write text to path through a temporary file and a rename: all or nothing."""
    _replace_from(path.with_name(f".{path.name}.tmp"), path, lambda t: t.write_text(text))


def atomic_savez(path: Path, **arrays: np.ndarray) -> None:
    """np.savez to path through a temporary file and a rename: all or nothing."""
    import numpy as np

    _replace_from(path.with_name(f".{path.stem}.tmp.npz"), path, lambda t: np.savez(t, **arrays))


def write_config(path: Path, fields: dict) -> None:
    """A directory's config (a dataclass's asdict) as indented JSON, atomically."""
    atomic_write_text(path, json.dumps(fields, indent=2) + "\n")


def read_config(out: Path, name: str, kind: str, version: int) -> dict:
    """The JSON config `name` of the `kind` directory `out`, at format `version`.

    Raises:
        SepmjError: no such file (not a `kind` directory), unreadable or not
            JSON, or another format version.
    """
    p = out / name
    try:
        raw = json.loads(p.read_text())
    except FileNotFoundError:
        raise SepmjError(f"{out} is not a {kind} directory (no {name})") from None
    except (OSError, json.JSONDecodeError) as e:
        raise SepmjError(f"cannot read {p}: {e}") from None
    if raw.get("format_version") != version:
        raise SepmjError(f"{p}: unsupported {kind} format {raw.get('format_version')}")
    return raw


def create_run_dir(out: Path, kind: str, subdir: str, scenario_src: Path, save) -> None:
    """Create a campaign or sweep directory: `subdir`, the scenario copy, then
    the config (last, so that a directory with a config has its scenario).

    Args:
        out: the directory; kind: "campaign" or "sweep", for the message.
        subdir: the folder of its parts ("chunks", "points").
        scenario_src: the scenario file to copy to out/scenario.toml.
        save: writes the config, save(out).

    Raises:
        SepmjError: the directory cannot be written.
    """
    import shutil

    try:
        (out / subdir).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(scenario_src, out / SCENARIO_COPY)
        save(out)
    except OSError as e:
        raise SepmjError(f"cannot write {kind} directory {out}: {e.strerror}") from None
