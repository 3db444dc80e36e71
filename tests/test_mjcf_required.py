"""Every MJCF element the engine needs is checked when the model is loaded.

Each element of `sepmj.sim.mjcf_required.REQUIRED` (the list the checker uses,
so an element the engine starts to need is covered here without a new test) is
removed in turn from a copy of the packaged MJCF; a scenario pointing at the
copy must make `sepmj simulate` exit 2 with one paragraph naming the MJCF file,
the element's kind and name and what was expected: no traceback, nothing
written (README reserves exit 1 for a diverged simulation).
"""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from sepmj.cli.main import main
from sepmj.core import scenario
from sepmj.core.paths import mjcf_dir
from sepmj.sim.mjcf_required import REQUIRED, Required

PAPER_TEXT = scenario.packaged_scenario_path().read_text()
# MJCF tags that can carry each kind's name
TAGS = {
    "body": ("body",),
    "joint": ("joint", "freejoint"),
    "site": ("site",),
    "tendon": ("spatial", "fixed"),
    "equality": ("weld", "connect", "joint", "distance"),
    "sensor": ("distance",),
    "numeric": ("numeric",),
}
SECTION = {"equality": "equality", "sensor": "sensor", "tendon": "tendon"}


def _remove(root: ET.Element, r: Required) -> int:
    """Remove requirement r's element(s) from the MJCF tree; how many went."""
    parents = {c: p for p in root.iter() for c in p}
    if r.kind == "collision geom":
        body = next(b for b in root.iter("body") if b.get("name") == r.name)
        gone = [(body, g) for g in body.findall("geom")]
    else:
        scope = root
        if r.kind in SECTION:  # e.g. the sensor 'clearance' is a <distance> in <sensor>
            scope = root.find(SECTION[r.kind])
        gone = [
            (parents[e], e)
            for e in scope.iter()
            if e.tag in TAGS[r.kind] and e.get("name") == r.name and e is not scope
        ]
    for parent, e in gone:
        parent.remove(e)
    return len(gone)


def _case(tmp_path: Path, edit) -> tuple[Path, Path]:
    """A copy of the packaged MJCF with vehicle.xml edited, and a scenario using it."""
    d = tmp_path / "case"
    d.mkdir()
    for f in ("scene.xml", "vehicle.xml"):
        shutil.copyfile(mjcf_dir() / f, d / f)
    tree = ET.parse(d / "vehicle.xml")
    edit(tree.getroot())
    tree.write(d / "vehicle.xml")
    toml = d / "mine.toml"
    toml.write_text(PAPER_TEXT.replace('name = "paper"', 'name = "mine"', 1))
    return toml, d / "scene.xml"


def _simulate_fails(tmp_path: Path, toml: Path, capsys) -> str:
    out = tmp_path / "out"
    rc = main(["simulate", str(toml), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err and err.count("\n") == 1, err  # one paragraph
    assert not out.exists()
    return err


def test_required_list_is_the_engines():
    names = {(r.kind, r.name) for r in REQUIRED}
    assert len(REQUIRED) >= 20
    for known in (
        ("body", "booster"),
        ("body", "chute"),
        ("joint", "payload"),
        ("site", "booster_nozzle"),
        ("site", "payload_chute_stowage"),
        ("tendon", "spring"),
        ("tendon", "riser"),
        ("equality", "clamp"),
        ("sensor", "clearance"),
        ("collision geom", "payload"),
        ("numeric", "stage_gap"),
    ):
        assert known in names
    assert {r.kind for r in REQUIRED} <= set(TAGS) | {"collision geom"}


@pytest.mark.parametrize("r", REQUIRED, ids=lambda r: f"{r.kind}-{r.name}")
def test_each_missing_element_is_bad_input(tmp_path, capsys, r):
    removed = []
    toml, scene = _case(tmp_path, lambda root: removed.append(_remove(root, r)))
    assert removed[0] >= 1, f"{r.kind} '{r.name}' is not in the packaged MJCF"
    err = _simulate_fails(tmp_path, toml, capsys)
    assert str(scene) in err and "vehicle.xml" in err
    assert f"{r.kind} '{r.name}'" in err
    assert "expected" in err and r.expect in err


def test_a_site_on_the_wrong_body_is_bad_input(tmp_path, capsys):
    def move(root):
        site = next(s for s in root.iter("site") if s.get("name") == "booster_nozzle")
        booster = next(b for b in root.iter("body") if b.get("name") == "booster")
        payload = next(b for b in root.iter("body") if b.get("name") == "payload")
        booster.remove(site)
        payload.append(site)

    toml, scene = _case(tmp_path, move)
    err = _simulate_fails(tmp_path, toml, capsys)
    assert "site 'booster_nozzle' is in body 'payload'" in err and "in body 'booster'" in err


def test_unchanged_copy_still_runs_to_the_model(tmp_path):
    toml, _ = _case(tmp_path, lambda root: None)
    from sepmj.sim.model import build

    assert build(scenario.load(toml)).model.nv == 15
