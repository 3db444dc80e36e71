"""Regenerate tests/data/regression_mc2000.json: the hashes of a fixed campaign.

The fixture pins every array of the `samples.npz` that a 2,000-run paper-case
Monte Carlo campaign at seed 7 writes, as SHA-256 digests of the raw bytes
(with dtype and shape). `tests/test_regression.py` reruns that campaign and
requires every digest to match: a refactor that changes no behaviour keeps
every bit. Rerun this tool only when a change is meant to move the numbers,
and say so in the commit.

    python tools/make_regression.py            # rewrite the fixture
    python tools/make_regression.py --check    # compare, exit 1 on a mismatch
    python tools/make_regression.py --check --scenario paper-vehicle
                                               # the paper case in the vehicle format

With --scenario, the campaign runs on that scenario (a packaged name or a file)
and is compared with the same fixture: the paper case written another way must
give the same bits.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

FIXTURE = Path(__file__).resolve().parents[1] / "tests" / "data" / "regression_mc2000.json"
RUNS, SEED = 2000, 7


def digests(npz: Path) -> dict[str, dict]:
    """Per array of an .npz: dtype, shape and the SHA-256 of its C-ordered bytes."""
    with np.load(npz) as z:
        return {
            k: {
                "dtype": str(z[k].dtype),
                "shape": list(z[k].shape),
                "sha256": hashlib.sha256(np.ascontiguousarray(z[k]).tobytes()).hexdigest(),
            }
            for k in sorted(z.files)
        }


def campaign_digests(workdir: Path, scenario: str | None = None) -> dict[str, dict]:
    """Run the fixed campaign in workdir (on scenario, default the paper case) and
    hash its samples.npz."""
    from sepmj.cli.main import main

    out = workdir / "mc"
    argv = ["mc", *([scenario] if scenario else [])]
    rc = main([*argv, "--runs", str(RUNS), "--seed", str(SEED), "--out", str(out), "--quiet"])
    if rc != 0:
        raise SystemExit(f"sepmj mc exited {rc}")
    return digests(out / "samples.npz")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    ap.add_argument("--scenario", help="run the campaign on this scenario (with --check)")
    args = ap.parse_args()
    if args.scenario and not args.check:
        ap.error("--scenario needs --check: the fixture is the paper case's")
    with tempfile.TemporaryDirectory() as d:
        got = campaign_digests(Path(d), args.scenario)
    if args.check:
        want = json.loads(FIXTURE.read_text())["arrays"]
        bad = sorted(k for k in set(want) | set(got) if want.get(k) != got.get(k))
        print("identical" if not bad else f"differ: {', '.join(bad)}")
        return 1 if bad else 0
    FIXTURE.write_text(
        json.dumps({"runs": RUNS, "seed": SEED, "scenario": "paper", "arrays": got}, indent=1)
        + "\n"
    )
    print(f"wrote {FIXTURE} ({len(got)} arrays)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
