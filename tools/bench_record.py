"""Size and write time of the Rerun recordings against a reference commit, in one run.

Writes `separation.rrd` of the paper case (`write_recording`, the recording of
`sepmj simulate`) and `campaign.rrd` of a small Monte Carlo campaign
(`write_campaign_recording`, which re-runs the worst sample) with this tree's
code and with the code of --ref (default 9e54153, extracted with `git archive`),
each in a fresh interpreter, alternately, --repeat times. Reports the file
sizes, the median write times and the ratios this/ref. The simulation that
feeds `write_recording` is outside the timed part; the campaign is run once,
by this tree, and both versions record the same directory.

Usage: python tools/bench_record.py [--ref 9e54153] [--repeat 5] [--runs 200] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# Run in the child interpreter, with the tree to measure first on sys.path.
CHILD = r"""
import json, sys, time
from pathlib import Path
out, campaign = Path(sys.argv[1]), Path(sys.argv[2])
from sepmj.core import scenario
from sepmj.sim import engine
from sepmj.views import record
from sepmj.views.campaign_record import write_campaign_recording
sc = scenario.load(None, [])
eng = engine.Engine(sc, 1, nthread=1)
res = eng.run(trace=True)
t0 = time.perf_counter()
record.write_recording(out / "separation.rrd", res, eng.vehicle, sc)
t1 = time.perf_counter()
write_campaign_recording(out / "campaign.rrd", campaign)
t2 = time.perf_counter()
print(json.dumps({
    "separation_s": t1 - t0, "campaign_s": t2 - t1,
    "separation_bytes": (out / "separation.rrd").stat().st_size,
    "campaign_bytes": (out / "campaign.rrd").stat().st_size,
}))
"""


def _extract(ref: str, dest: Path) -> Path:
    """The sepmj package and mjcf of commit ref, under dest."""
    dest.mkdir(parents=True)
    tar = dest / "ref.tar"
    with tar.open("wb") as f:
        subprocess.run(["git", "archive", ref, "sepmj", "mjcf"], cwd=ROOT, stdout=f, check=True)
    with tarfile.open(tar) as t:
        t.extractall(dest, filter="data")
    return dest


def _measure(tree: Path, campaign: Path, out: Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    code = f"import sys; sys.path.insert(0, {str(tree)!r})\n" + CHILD
    proc = subprocess.run(
        [sys.executable, "-c", code, str(out), str(campaign)],
        capture_output=True,
        text=True,
        cwd=out,
    )
    if proc.returncode:
        raise SystemExit(f"measuring {tree} failed:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", default="9e54153", help="the reference commit (default 9e54153)")
    ap.add_argument("--repeat", type=int, default=5, help="runs of each version (default 5)")
    ap.add_argument("--runs", type=int, default=200, help="campaign samples (default 200)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="sepmj-bench-record-") as tmp:
        tmp = Path(tmp)
        ref_tree = _extract(args.ref, tmp / "ref")
        campaign = tmp / "mc"
        mc = ["mc", "--runs", str(args.runs), "--out", str(campaign), "--quiet", "--no-progress"]
        subprocess.run(
            [
                sys.executable,
                "-c",
                f"from sepmj.cli.main import main; raise SystemExit(main({mc!r}))",
            ],
            cwd=ROOT,
            check=True,
        )
        rows: dict[str, list[dict]] = {"this": [], "ref": []}
        for i in range(args.repeat):
            rows["ref"].append(_measure(ref_tree, campaign, tmp / f"ref{i}"))
            rows["this"].append(_measure(ROOT, campaign, tmp / f"this{i}"))
    fig: dict = {"ref": args.ref, "repeat": args.repeat, "campaign_runs": args.runs}
    for what in ("separation", "campaign"):
        for who in ("this", "ref"):
            fig[f"{what}_bytes_{who}"] = rows[who][-1][f"{what}_bytes"]
            fig[f"{what}_s_{who}"] = statistics.median(r[f"{what}_s"] for r in rows[who])
        fig[f"{what}_size_ratio"] = fig[f"{what}_bytes_this"] / fig[f"{what}_bytes_ref"]
        fig[f"{what}_time_ratio"] = fig[f"{what}_s_this"] / fig[f"{what}_s_ref"]
    for what in ("separation", "campaign"):
        print(
            f"{what}.rrd: {fig[f'{what}_bytes_this'] / 1e6:.3f} MB vs "
            f"{fig[f'{what}_bytes_ref'] / 1e6:.3f} MB (ratio {fig[f'{what}_size_ratio']:.3f}); "
            f"write {fig[f'{what}_s_this']:.3f} s vs {fig[f'{what}_s_ref']:.3f} s "
            f"(ratio {fig[f'{what}_time_ratio']:.3f}, median of {args.repeat})"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(fig, indent=2) + "\n")


if __name__ == "__main__":
    main()
