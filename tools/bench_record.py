"""Size and write time of the Rerun recordings against a reference commit, in one run.

Writes `separation.rrd` of the paper case (`write_recording`, the recording of
`sepmj simulate`) and `campaign.rrd` of a small Monte Carlo campaign
(`write_campaign_recording`, which re-runs the worst sample) with this tree's
code and with the code of --ref (default 9e54153). The reference's package is
extracted with `git archive` and renamed `sepmj_ref`, so both versions load in
ONE interpreter and their writes alternate, --repeat times each: on a shared
machine whose load comes and goes, both then see the same load, which separate
interpreters did not (their ratio swung from 0.6 to 1.5 between runs). Both
record the same traced run and the same campaign directory (run once, by this
tree). Reports the file sizes and, per recording, the minimum and the median
of the wall and CPU (process, all threads) write times, with the ratios
this/ref.

Usage: python tools/bench_record.py [--ref 9e54153] [--repeat 15] [--runs 100] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# Run in the child interpreter: argv = ref_root, out, campaign, repeat.
CHILD = r"""
import json, sys, time
from pathlib import Path
sys.path.insert(0, sys.argv[1])
sys.path.insert(0, @ROOT@)
out, campaign, repeat = Path(sys.argv[2]), Path(sys.argv[3]), int(sys.argv[4])
campaign_ref = Path(sys.argv[5])
from sepmj.core import scenario
from sepmj.sim import engine
from sepmj.views import record as rec_this
from sepmj.views import campaign_record as camp_this
from sepmj_ref.views import record as rec_ref
from sepmj_ref.views import campaign_record as camp_ref
sc = scenario.load(None, [])
eng = engine.Engine(sc, 1, nthread=1)
res = eng.run(trace=True)
writers = {
    ("separation", "this"): lambda p: rec_this.write_recording(p, res, eng.vehicle, sc),
    ("separation", "ref"): lambda p: rec_ref.write_recording(p, res, eng.vehicle, sc),
    ("campaign", "this"): lambda p: camp_this.write_campaign_recording(p, campaign),
    ("campaign", "ref"): lambda p: camp_ref.write_campaign_recording(p, campaign_ref),
}
times = {f"{w}_{v}": {"wall": [], "cpu": []} for w, v in writers}
sizes = {}
for k in range(repeat + 1):  # the first round warms up and is not counted
    for (what, who), write in writers.items():
        p = out / f"{what}_{who}.rrd"
        t0, c0 = time.perf_counter(), time.process_time()
        write(p)
        t1, c1 = time.perf_counter(), time.process_time()
        if k:
            times[f"{what}_{who}"]["wall"].append(t1 - t0)
            times[f"{what}_{who}"]["cpu"].append(c1 - c0)
        sizes[f"{what}_{who}"] = p.stat().st_size
print(json.dumps({"times": times, "sizes": sizes}))
"""


def _extract(ref: str, dest: Path) -> Path:
    """The sepmj package of commit ref as `sepmj_ref` under dest (its imports rewritten)."""
    dest.mkdir(parents=True)
    tar = dest / "ref.tar"
    with tar.open("wb") as f:
        subprocess.run(["git", "archive", ref, "sepmj", "mjcf"], cwd=ROOT, stdout=f, check=True)
    with tarfile.open(tar) as t:
        t.extractall(dest, filter="data")
    pkg = dest / "sepmj_ref"
    (dest / "sepmj").rename(pkg)
    # "sepmj." in imports and module-path strings; resources.files("sepmj") (the
    # mjcf and scenarios) stays this tree's, the same inputs for both.
    pattern = re.compile(r"(?<![\w/-])sepmj(?=\.\w)")
    for py in pkg.rglob("*.py"):
        py.write_text(pattern.sub("sepmj_ref", py.read_text()))
    return dest


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", default="9e54153", help="the reference commit (default 9e54153)")
    ap.add_argument("--repeat", type=int, default=15, help="writes of each (default 15)")
    ap.add_argument("--runs", type=int, default=100, help="campaign samples (default 100)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="sepmj-bench-record-") as tmp:
        tmp = Path(tmp)
        ref_root = _extract(args.ref, tmp / "ref")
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
        # the same campaign for the reference, with the scenario copy it can read
        # (its packaged paper case: the same numbers, without the keys added since)
        campaign_ref = tmp / "mc_ref"
        shutil.copytree(campaign, campaign_ref)
        old_paper = subprocess.run(
            ["git", "show", f"{args.ref}:sepmj/scenarios/paper.toml"],
            cwd=ROOT, capture_output=True, text=True, check=True,
        ).stdout  # fmt: skip
        (campaign_ref / "scenario.toml").write_text(old_paper)
        out = tmp / "out"
        out.mkdir()
        code = CHILD.replace("@ROOT@", repr(str(ROOT)))
        argv = [str(ref_root), str(out), str(campaign), str(args.repeat), str(campaign_ref)]
        proc = subprocess.run(
            [sys.executable, "-c", code, *argv], capture_output=True, text=True, cwd=out
        )
        if proc.returncode:
            raise SystemExit(f"measuring failed:\n{proc.stderr}")
        raw = json.loads(proc.stdout.strip().splitlines()[-1])
    fig: dict = {"ref": args.ref, "repeat": args.repeat, "campaign_runs": args.runs}
    for what in ("separation", "campaign"):
        for who in ("this", "ref"):
            t = raw["times"][f"{what}_{who}"]
            fig[f"{what}_bytes_{who}"] = raw["sizes"][f"{what}_{who}"]
            for kind in ("wall", "cpu"):
                fig[f"{what}_{kind}_min_s_{who}"] = min(t[kind])
                fig[f"{what}_{kind}_median_s_{who}"] = statistics.median(t[kind])
        fig[f"{what}_size_ratio"] = fig[f"{what}_bytes_this"] / fig[f"{what}_bytes_ref"]
        for kind in ("wall", "cpu"):
            for stat in ("min", "median"):
                k = f"{what}_{kind}_{stat}_s"
                fig[f"{k}_ratio"] = fig[f"{k}_this"] / fig[f"{k}_ref"]
    for what in ("separation", "campaign"):
        f = {k[len(what) + 1 :]: v for k, v in fig.items() if k.startswith(what)}
        print(
            f"{what}.rrd: {f['bytes_this'] / 1e6:.3f} MB vs {f['bytes_ref'] / 1e6:.3f} MB "
            f"(ratio {f['size_ratio']:.3f})"
        )
        for kind in ("wall", "cpu"):
            print(
                f"  {kind:4s} write, min {f[f'{kind}_min_s_this']:.3f} s vs "
                f"{f[f'{kind}_min_s_ref']:.3f} s (ratio {f[f'{kind}_min_s_ratio']:.3f}); "
                f"median {f[f'{kind}_median_s_this']:.3f} s vs {f[f'{kind}_median_s_ref']:.3f} s "
                f"(ratio {f[f'{kind}_median_s_ratio']:.3f}); {args.repeat} alternating writes"
            )
    if args.json:
        Path(args.json).write_text(json.dumps(fig, indent=2) + "\n")


if __name__ == "__main__":
    main()
