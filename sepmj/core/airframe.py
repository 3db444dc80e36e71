"""The two-stage engine's airframe (`mjcf/vehicle.xml`), and whether a vehicle's
geometry is it (`sepmj.core.twostage`).

The numbers are stated once, in the MJCF: `airframe` reads them, in the vehicle
format's terms (stations aft of each body's forward end), and
`tools/make_paper_vehicle.py` writes the paper case's geometry from them.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from functools import cache

from sepmj.core.paths import mjcf_dir
from sepmj.core.vschema import Body, VehicleScenario
from sepmj.core.vsites import site_of

# The two-stage engine's airframe is mjcf/vehicle.xml's; a vehicle's geometry is
# that airframe when every dimension agrees to 1 nm (decimal numbers in two files
# differ by round-off only, far below this).
AIRFRAME_TOL_M = 1e-9
TWO_STAGE_MJCF = "vehicle.xml"
BOOSTER, PAYLOAD = "booster", "payload"


@dataclasses.dataclass(frozen=True)
class Airframe:
    """The two-stage airframe of `mjcf/vehicle.xml`, in the vehicle format's
    terms: stations aft of each body's forward end, m.

    Attributes:
        booster_length_m, payload_length_m, diameter_m: the stages' cylinders.
        nose_length_m: the payload's elliptic nose dome.
        fins, fin_span_m, fin_chord_m: the booster's fins at its aft end.
        gap_m: between the booster's forward face and the payload's aft face.
        sites: MJCF site name -> (body, station, y, z).
    """

    booster_length_m: float
    payload_length_m: float
    diameter_m: float
    nose_length_m: float
    fins: int
    fin_span_m: float
    fin_chord_m: float
    gap_m: float
    sites: dict


def _nums(text: str) -> list[float]:
    return [float(x) for x in text.split()]


@cache
def airframe() -> Airframe:
    """The airframe, read from the packaged MJCF once (the numbers are stated there)."""
    root = ET.parse(mjcf_dir() / TWO_STAGE_MJCF).getroot()
    custom = {n.get("name"): _nums(n.get("data"))[0] for n in root.iter("numeric")}
    geoms = {g.get("name"): g for g in root.iter("geom") if g.get("name")}
    fb = _nums(geoms["booster_body"].get("fromto"))
    dome = geoms["payload_dome"]
    fins = [g for name, g in geoms.items() if name.startswith("booster_fin_")]
    fin = _nums(fins[0].get("size"))
    x_cg = {BOOSTER: custom["booster_x_cg"], PAYLOAD: custom["payload_x_cg"]}
    sites = {}
    for body in root.iter("body"):
        name = body.get("name")
        if name in x_cg:
            for s in body.findall("site"):
                x, y, z = _nums(s.get("pos"))
                sites[s.get("name")] = (name, x_cg[name] - x, y, z)
    return Airframe(
        booster_length_m=fb[0] - fb[3],
        payload_length_m=custom["payload_length"],
        diameter_m=2 * _nums(geoms["booster_body"].get("size"))[0],
        nose_length_m=_nums(dome.get("size"))[0],
        fins=len(fins),
        fin_span_m=2 * max(fin[1], fin[2]),
        fin_chord_m=2 * fin[0],
        gap_m=custom["stage_gap"],
        # the booster's base (its aft end, the nozzle): the thrust's point
        sites=sites | {"booster_base": (BOOSTER, x_cg[BOOSTER] - fb[3], 0.0, 0.0)},
    )


def _near(a: float, b: float) -> bool:
    return abs(a - b) <= AIRFRAME_TOL_M


def same_site(sc: VehicleScenario, name: str, mjcf_site: str) -> str | None:
    """None if the vehicle's site is the MJCF's, else the reason."""
    got, want = site_of(sc, name), airframe().sites[mjcf_site]
    same = got is not None and got[0] == want[0]
    if not (same and all(_near(a, b) for a, b in zip(got[1:], want[1:], strict=True))):
        return (
            f"site '{name}' is not the two-stage airframe's {mjcf_site} "
            f"({want[0]} station {want[1]:g} m on the axis)"
        )
    return None


def airframe_reason(sc: VehicleScenario, booster: Body, payload: Body) -> str | None:
    a = airframe()
    gb, gp = booster.geometry, payload.geometry
    if gb is None or gp is None:
        return "booster and payload need geometry"
    want_b = dict(
        shape="cylinder", nose="flat", fins=a.fins, length_m=a.booster_length_m,
        diameter_m=a.diameter_m, fin_span_m=a.fin_span_m, fin_chord_m=a.fin_chord_m,
    )  # fmt: skip
    want_p = dict(
        shape="cylinder", nose="ellipsoid", fins=0, length_m=a.payload_length_m,
        diameter_m=a.diameter_m, nose_length_m=a.nose_length_m,
    )  # fmt: skip
    for body, g, want in ((booster, gb, want_b), (payload, gp, want_p)):
        for k, v in want.items():
            got = getattr(g, k)
            if not (_near(got, v) if isinstance(v, float) else got == v):
                return (
                    f"{body.name}'s geometry.{k} = {got} is not the two-stage airframe's {v} "
                    f"(mjcf/{TWO_STAGE_MJCF})"
                )
    pb, pp = booster.placement, payload.placement
    want_x = -(a.payload_length_m + a.gap_m)
    if not (
        all(_near(v, 0.0) for v in (pp.x_m, pp.y_m, pp.z_m, pb.y_m, pb.z_m))
        and _near(pb.x_m, want_x)
        and pb.roll_deg == 0.0
        and pp.roll_deg == 0.0
    ):
        return (
            f"the stages are not placed as the two-stage airframe's (payload at 0, booster at "
            f"x = {want_x:g} m: a {a.gap_m * 1000:g} mm gap, no roll)"
        )
    if booster.y_cg_m or booster.z_cg_m or payload.y_cg_m or payload.z_cg_m:
        return "the two-stage engine's CGs are on the axis (y_cg_m = z_cg_m = 0)"
    return None
