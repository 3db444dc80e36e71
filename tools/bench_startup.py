"""Start-up time of the command line: `sepmj --help` and `sepmj COMMAND --help`.

Median (and min, max) of N wall times (default 5) of `python -m sepmj --help`
and of each `python -m sepmj COMMAND --help`, against plain `python -c pass`
in the same run, so that the figures read as "this much more than the
interpreter's own start-up" on however loaded a machine. The measurements are
interleaved: each round times `python -c pass`, then every command, once each,
in turn for every tree.

`--tree DIR` (repeatable) times the sepmj of source tree DIR (put first on
PYTHONPATH); by default the tree this tool belongs to. Two trees (say a
detached copy of main, and a branch) are measured alternately in each round,
so the load of the machine falls on both alike.

Usage: python tools/bench_startup.py [-n 5] [--tree DIR ...] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUDGET_S = 0.5  # issue #36: `sepmj --help` and `sepmj COMMAND --help` under this

_WHERE = "import sepmj; print(sepmj.__file__)"
_COMMANDS = (
    "from sepmj.cli.main import build_parser; p = build_parser(); "
    "print(' '.join(sorted(next(a for a in p._actions if a.dest == 'command').choices)))"
)


def _env(tree: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(tree), *filter(None, [env.get("PYTHONPATH")])])
    env.pop("PYTHONSTARTUP", None)
    return env


def _run(argv: list[str], env: dict[str, str], tree: Path, out=subprocess.DEVNULL):
    # in the tree: `python -m` puts the working directory first on sys.path
    done = subprocess.run(argv, env=env, cwd=tree, stdout=out, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)}: exit {done.returncode}\n{done.stderr}")
    return done


def _wall_s(argv: list[str], env: dict[str, str], tree: Path) -> float:
    t0 = time.perf_counter()
    _run(argv, env, tree)
    return time.perf_counter() - t0


def measure(trees: list[Path], n: int) -> dict:
    """{tree: {label: [wall_s, ...]}}, "python -c pass" among the labels."""
    envs = {t: _env(t) for t in trees}
    cases = {}
    for t in trees:
        where = _run([sys.executable, "-c", _WHERE], envs[t], t, subprocess.PIPE).stdout.strip()
        if not Path(where).is_relative_to(t):
            raise SystemExit(f"{t}: imports sepmj from {where}, not from this tree")
        names = _run([sys.executable, "-c", _COMMANDS], envs[t], t, subprocess.PIPE).stdout.split()
        cases[t] = {"python -c pass": [sys.executable, "-c", "pass"]}
        cases[t]["sepmj --help"] = [sys.executable, "-m", "sepmj", "--help"]
        for c in names:
            cases[t][f"sepmj {c} --help"] = [sys.executable, "-m", "sepmj", c, "--help"]
    walls: dict = {str(t): {label: [] for label in cases[t]} for t in trees}
    for _ in range(n):
        for t in trees:
            for label, argv in cases[t].items():
                walls[str(t)][label].append(_wall_s(argv, envs[t], t))
    return walls


def report(walls: dict) -> dict:
    """Median, min and max per case, and each median's excess over python -c pass."""
    out = {}
    for tree, cases in walls.items():
        base = statistics.median(cases["python -c pass"])
        out[tree] = {
            label: {
                "median_s": statistics.median(w),
                "min_s": min(w),
                "max_s": max(w),
                "over_python_s": statistics.median(w) - base,
                "ratio_to_python": statistics.median(w) / base,
                "walls_s": w,
            }
            for label, w in cases.items()
        }
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-n", type=int, default=5, help="rounds (default 5)")
    ap.add_argument("--tree", type=Path, action="append", help="source tree (repeatable)")
    ap.add_argument("--json", type=Path, help="also write the figures to this file")
    args = ap.parse_args(argv)
    trees = [t.resolve() for t in (args.tree or [ROOT])]
    res = report(measure(trees, args.n))
    try:
        load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        load = "?"
    print(f"median of {args.n}, {os.cpu_count()} cores, load average {load}")
    for tree, rows in res.items():
        print(f"\n{tree}")
        heads = ("median s", "min s", "max s", "- python", "x python")
        print(f"  {'':28s} " + " ".join(f"{h:>9s}" for h in heads))
        for label, r in rows.items():
            flag = "" if label.startswith("python") or r["median_s"] < BUDGET_S else "  over 0.5 s"
            print(
                f"  {label:28s} {r['median_s']:9.3f} {r['min_s']:9.3f} {r['max_s']:9.3f} "
                f"{r['over_python_s']:9.3f} {r['ratio_to_python']:9.1f}{flag}"
            )
    if args.json:
        args.json.write_text(json.dumps({"n": args.n, "load": load, "trees": res}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
