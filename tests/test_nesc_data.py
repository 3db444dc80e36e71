"""tools/nesc_data.py: reading the NASA check-case data, its median, and the comparison.

Synthetic files in NESC's format test the wrap-around and the comparison's arithmetic;
the published files (../shared/nesc, skipped without them) test the reading.
"""

from __future__ import annotations

import numpy as np
import pytest

from sepmj.physics import wgs84
from tests.conftest import load_tool

nd = load_tool("nesc_data")
FT = nd.FT_M
needs_data = pytest.mark.skipif(not nd.DATA_DIR.is_dir(), reason="no ../shared/nesc data")

HEADER = (
    "time,altitudeMsl_ft,longitude_deg,latitude_deg,feVelocity_ft_s_X,feVelocity_ft_s_Y,"
    "feVelocity_ft_s_Z,eulerAngle_deg_Yaw,eulerAngle_deg_Pitch,eulerAngle_deg_Roll,"
    "bodyAngularRateWrtEi_deg_s_Roll,bodyAngularRateWrtEi_deg_s_Pitch,"
    "bodyAngularRateWrtEi_deg_s_Yaw,localGravity_ft_s2"
)


def _write(folder, sim: str, yaw: float, alt_ft: float, dt: float = 0.1) -> None:
    """A fake case-1 file: constant values but altitude and yaw, 0..30 s."""
    t = np.arange(int(round(30 / dt)) + 1) * dt
    cols = [t, alt_ft + 0 * t, 0 * t, 0 * t, 0 * t, 0 * t, t, yaw + 0 * t]
    cols += [0 * t] * 5 + [32.0 + 0 * t]
    folder.mkdir(parents=True, exist_ok=True)
    np.savetxt(
        folder / f"Atmos_01_sim_{sim}.csv",
        np.column_stack(cols),
        delimiter=",",
        header=HEADER,
        comments="",
    )


@pytest.fixture
def fake(tmp_path):
    """Sims 01, 04, 05 (100 Hz) and 06 with yaw straddling +-180 deg, and sim 02 far off."""
    folder = tmp_path / nd.CASES[1].folder
    for sim, yaw, alt in (("01", 179.9, 1000.0), ("04", -179.9, 1001.0), ("06", 179.7, 1002.0)):
        _write(folder, sim, yaw, alt)
    _write(folder, "05", -179.8, 1003.0, dt=0.01)
    _write(folder, "02", 90.0, 1004.0)
    return tmp_path


def test_si_and_grid(fake):
    ref = nd.reference(1, fake)
    assert ref.t_s.shape == (301,)
    assert sorted(ref.sims) == ["01", "02", "04", "05", "06"]
    assert ref.sims["05"]["alt_m"].shape == (301,)
    assert ref.sims["05"]["v_down_m_s"] == pytest.approx(ref.t_s * FT, abs=1e-12)
    assert ref.median["alt_m"] == pytest.approx(np.full(301, 1002.0 * FT))
    assert ref.spread["alt_m"] == pytest.approx(np.full(301, 4.0 * FT))
    assert ref.median["local_gravity_m_s2"] == pytest.approx(np.full(301, 32.0 * FT))


def test_yaw_median_wraps_and_leaves_sim_02_out(fake):
    ref = nd.reference(1, fake)
    assert ref.members("yaw_deg") == ["01", "04", "05", "06"]
    assert ref.members("alt_m") == ["01", "02", "04", "05", "06"]
    # 179.7, 179.9, 180.1, 180.2 -> median 180.0, spread 0.5 (not 359.x, not 90 from sim 02)
    assert np.abs(nd.wrap_deg(ref.median["yaw_deg"] - 180.0)).max() < 1e-9
    assert ref.spread["yaw_deg"] == pytest.approx(np.full(301, 0.5))


def test_compare_counts_each_deviation_once(fake):
    ref = nd.reference(1, fake)
    t = np.arange(3001) * 0.01  # ours at 100 Hz
    ours = {
        "lat_deg": np.zeros_like(t),
        "lon_deg": np.zeros_like(t),
        "alt_m": np.full_like(t, 1002.0 * FT) + 0.2,  # within case 1's 0.3 m
        "v_down_m_s": t * FT + 0.04 * (t > 20),  # over 0.03 m/s after 20 s
        "yaw_deg": np.full_like(t, -179.6),  # 0.4 deg from 180, across the wrap
    }
    rows = {r.variable: r for r in nd.compare(1, ours, t, ref=ref)}
    assert list(rows) == ["north_m", "east_m", "horizontal_m", "alt_m", "v_down_m_s", "yaw_deg"]
    assert rows["alt_m"].max_dev == pytest.approx(0.2)
    assert rows["alt_m"].passed and rows["alt_m"].tolerance == 0.3
    assert rows["v_down_m_s"].max_dev == pytest.approx(0.04)
    assert not rows["v_down_m_s"].passed
    assert rows["yaw_deg"].max_dev == pytest.approx(0.4) and rows["yaw_deg"].passed
    assert rows["horizontal_m"].max_dev == 0.0
    # a shortened run is compared over its own length only
    short = {k: v[:1001] for k, v in ours.items()}
    rows = {r.variable: r for r in nd.compare(1, short, t[:1001], ref=ref)}
    assert rows["v_down_m_s"].passed
    assert rows["v_down_m_s"].as_dict()["max_dev"] == pytest.approx(0.0, abs=1e-12)


def test_horizontal_offset_is_the_ellipsoids_distance():
    lat0, lon0, h = 40.0, 10.0, 5000.0
    lat, lon = lat0 + 2e-5, lon0 - 3e-5
    n, e = nd.north_east_m(lat, lon, lat0, lon0, h)
    chord = np.linalg.norm(
        wgs84.geodetic_to_ecef(lat, lon, h) - wgs84.geodetic_to_ecef(lat0, lon0, h)
    )
    assert np.hypot(n, e) == pytest.approx(chord, rel=1e-4)  # first order in a 3 m offset
    assert n > 0 > e


def test_a_wrong_position_fails_the_horizontal_check(fake):
    ref = nd.reference(1, fake)
    east = 0.5 / (wgs84.A_M + 1002 * FT)  # 0.5 m east, in rad
    ours = {
        "lat_deg": np.zeros(301),
        "lon_deg": np.full(301, np.degrees(east)),
        "alt_m": ref.median["alt_m"],
    }
    rows = {r.variable: r for r in nd.compare(1, ours, nd.GRID_S, ref=ref)}
    assert rows["east_m"].max_dev == pytest.approx(0.5, rel=1e-9)
    assert not rows["horizontal_m"].passed and rows["north_m"].passed


def test_figure_is_written(fake, tmp_path):
    ref = nd.reference(1, fake)
    path = nd.figure(1, ref.median, ref.t_s, tmp_path / "docs" / "nesc_case_01.png", ref=ref)
    assert path.stat().st_size > 10_000


@needs_data
def test_published_files_read_as_the_readme_says():
    for case in nd.CASES:
        ref = nd.reference(case)
        sims = sorted(ref.sims)
        assert sims == (
            ["01", "02", "04", "05", "06"]
            if case in (2, 3)
            else ["01", "02", "03", "04", "05", "06"]
        )
        for s in sims:
            assert ("yaw_deg" in ref.sims[s]) == (s != "03")
        assert ref.median["alt_m"][0] == pytest.approx(nd.CASES[case].alt_m, abs=1e-6)
    # sim 05 (100 Hz) lands on the grid: its 30 s value is its last row
    path = nd.DATA_DIR / nd.CASES[9].folder / "Atmos_09_sim_05.csv"
    if not path.exists():  # the copy in tests/data/nesc is gzipped
        path = path.with_suffix(".csv.gz")
    last = nd.read_sim(path)
    assert nd.reference(9).sims["05"]["alt_m"][-1] == last["alt_m"][-1]


def test_missing_data_is_an_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="Atmos_06_sim"):
        nd.reference(6, tmp_path)
