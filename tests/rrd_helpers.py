"""Reading .rrd files back in tests (rerun-sdk 0.41's chunk API), and the CLI."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr


def rerun_cli() -> str:
    """The `rerun` executable: on PATH, else beside this Python."""
    exe = shutil.which("rerun")
    return exe if exe is not None else str(Path(sys.executable).parent / "rerun")


def chunks(path: Path) -> dict[str, list[rr.chunk.Chunk]]:
    """The recording store's chunks by entity path (no leading slash)."""
    reader = rr.chunk.RrdReader(path)
    assert len(reader.recordings()) == 1
    out: dict[str, list] = {}
    for c in reader.stream().to_chunks():
        out.setdefault(c.entity_path.lstrip("/"), []).append(c)
    return out


def series(chunk_list: list[rr.chunk.Chunk], component: str) -> tuple[np.ndarray, list]:
    """Time (s) and values of one component over the temporal chunks, time-sorted."""
    times, values = [], []
    for c in chunk_list:
        if c.is_static:
            continue
        rb = c.to_record_batch()
        times.append(rb.column("sim_time").cast(pa.int64()).to_numpy() * 1e-9)
        values.extend(rb.column(component).to_pylist())
    t = np.concatenate(times)
    order = np.argsort(t, kind="stable")
    return t[order], [values[i] for i in order]


def assert_verifies(path: Path) -> None:
    """`rerun rrd verify` accepts the file."""
    import subprocess

    proc = subprocess.run(
        [rerun_cli(), "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def recording_names(path: Path) -> list[str]:
    """The recording's name properties (the ":name" columns of `__properties`)."""
    return [
        str(rb.column(col).to_pylist()[0][0])
        for ch in chunks(path).get("__properties", [])
        for rb in [ch.to_record_batch()]
        for col in rb.schema.names
        if col.endswith(":name")
    ]
