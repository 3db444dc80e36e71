"""The 2-D overlay of one panel: HUD, strip chart, close-up frames and labels.

`draw` paints onto the rendered views and also returns the mask of every
pixel it covered, so that segmentation counts only what stays visible.
"""

from __future__ import annotations

import numpy as np

from sepmj.views.video import canopy, framing, hud
from sepmj.views.video.layout import INSET_TITLES, INSETS
from sepmj.views.video.timeline import event_label, event_times

BORDER_RGB = (235, 235, 235)
LABEL_BG_RGB = (20, 24, 32)
RUN_LABEL_RGB = (255, 210, 60)
MARKER_RGB = {"booster": (255, 140, 50), "payload": (80, 150, 255)}
MARKER_RADIUS_PX = 11


class Canvas:
    """Pillow drawing on a frame, or (img None) the mask of the pixels it would cover.

    Args:
        img: (H, W, 3) uint8 to paint on, or None to compute the mask only.
        size: (W, H) of the panel.
    """

    _sprites: dict = {}  # (text, px, rgb) -> (fill mask, stroke mask): labels repeat

    def __init__(self, img: np.ndarray | None, size: tuple[int, int]) -> None:
        from PIL import Image, ImageDraw

        self.img = img
        if img is None:
            self.mask = Image.new("L", size, 0)
            self.md = ImageDraw.Draw(self.mask)
        else:
            self.pil = Image.fromarray(img)
            self.dr = ImageDraw.Draw(self.pil)

    def panel(self, rect) -> None:
        """A dimmed rectangle (x, y, w, h) to write on."""
        from PIL import Image

        x, y, w, h = rect
        if self.img is None:
            self.md.rectangle([x, y, x + w - 1, y + h - 1], fill=255)
            return
        sub = np.array(self.pil.crop((x, y, x + w, y + h)))
        hud.dim(sub, (0, 0, w, h))
        self.pil.paste(Image.fromarray(sub), (x, y))

    def text(self, xy, s: str, rgb, px: int, outlined: bool = False) -> None:
        """Text at xy (top left); outlined in black where it has no panel behind it."""
        f = hud.font(px)
        sw = 2 if outlined else 0
        if self.img is None:
            self.md.rectangle(self.md.textbbox(xy, s, font=f, stroke_width=sw), fill=255)
        elif not outlined:
            self.dr.text(xy, s, fill=rgb, font=f)
        else:  # stroked glyphs are slow to rasterise: keep each label's masks
            key = (s, px)
            if key not in self._sprites:
                from PIL import Image, ImageDraw

                x0, y0, x1, y1 = ImageDraw.Draw(Image.new("L", (1, 1))).textbbox(
                    (0, 0), s, font=f, stroke_width=sw
                )
                masks = []
                for width in (sw, 0):
                    m = Image.new("L", (x1 - x0, y1 - y0), 0)
                    ImageDraw.Draw(m).text(
                        (-x0, -y0), s, fill=255, font=f, stroke_width=width, stroke_fill=255
                    )
                    masks.append(m)
                self._sprites[key] = (masks, (x0, y0))
            (stroke, fill), (x0, y0) = self._sprites[key]
            at = (int(round(xy[0] + x0)), int(round(xy[1] + y0)))
            self.pil.paste((0, 0, 0), at, stroke)
            self.pil.paste(tuple(rgb), at, fill)

    def marker(self, uv, rgb, radius: int) -> None:
        """A ring of radius px about pixel uv: where a stage is when it is small."""
        u, v = uv
        box = [u - radius, v - radius, u + radius, v + radius]
        if self.img is None:
            self.md.ellipse(box, outline=255, width=3)
        else:
            self.dr.ellipse(box, outline=rgb, width=3)

    def outline(self, rect, rgb, width: int) -> None:
        x, y, w, h = rect
        box = [x, y, x + w - 1, y + h - 1]
        if self.img is None:
            self.md.rectangle(box, outline=255, width=width)
        else:
            self.dr.rectangle(box, outline=rgb, width=width)

    def cover(self, box) -> None:
        """Mark box [x0, y0, x1, y1] as covered (what the RGB path paints there itself)."""
        if self.img is None:
            self.md.rectangle(box, fill=255)

    def result(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        if self.img is None:
            return None, np.asarray(self.mask) > 0
        return np.asarray(self.pil), None


def _box(rect) -> list[int]:
    x, y, w, h = rect
    return [x, y, x + w - 1, y + h - 1]


def hud_lines(sr, k: int) -> list[tuple[str, tuple]]:
    """The HUD's text lines at sample k, with colours."""
    run = sr.run
    t = float(run.tr["t_s"][k])
    d = float(run.at("d_rel", k))
    c = float(run.at("clearance", k))
    low = min(float(sr.min_clear[k]), c)
    safe = run.safe_distance_m
    cds = float(run.at("chute_cd_s", k))
    ok = hud.TEXT_RGB if d >= safe or t <= 0 else hud.WARN_RGB
    lines = []
    if run.label:
        lines.append((run.label, sr.label_rgb))
    lines += [
        (f"t = {t:+.3f} s   {event_label(run, k, sr.spec.fps)}", hud.TEXT_RGB),
        (f"d_rel = {d:6.2f} m   (safe {safe:g} m)", ok),
        (f"clearance = {c:.3f} m   (min {low:.3f} m)", hud.TEXT_RGB),
        (
            f"payload  M {float(run.at('mach_payload', k)):.2f}   "
            f"q {float(run.at('q_payload', k)) / 1e3:.1f} kPa",
            hud.TEXT_RGB,
        ),
        (
            f"booster  M {float(run.at('mach_booster', k)):.2f}   "
            f"q {float(run.at('q_booster', k)) / 1e3:.1f} kPa",
            hud.TEXT_RGB,
        ),
    ]
    if int(run.at("phase", k)) >= 2:
        lines.append(
            (
                f"canopy D0 {canopy.nominal_diameter_m(cds):.2f} m   S·C_D {cds:.3f} m2",
                hud.TEXT_RGB,
            )
        )
    return lines


def draw(sr, img: np.ndarray | None, k: int, cams: dict):
    """Paint the overlay of sample k; returns (image or None, covered mask (H, W) bool)."""
    lay, run, px = sr.layout, sr.run, sr.layout.font_px
    cv = Canvas(img, (lay.width, lay.height))
    # HUD
    lines = hud_lines(sr, k)
    x, y, w, _ = lay.hud
    cv.panel((x, y, w, int(px * 1.3 * len(lines) + 12)))
    for i, (s, rgb) in enumerate(lines):
        cv.text((x + 8, y + 6 + int(i * px * 1.3)), s, rgb, px)
    # strip chart
    cv.cover(_box(lay.chart))
    if img is not None:
        if sr.chart is None:
            ts = run.tr["t_s"]  # the whole run, whatever the window: key frames use it too
            t_start, t_end = ts[0], ts[-1]
            top = max(float(np.nanmax(r.series("d_rel"))) for r, _ in sr.chart_runs)
            sr.chart = hud.StripChart(
                lay.chart,
                (float(t_start), float(t_end)),
                run.safe_distance_m,
                max(top, run.safe_distance_m) * 1.1,
                event_times(run.tr, None, run.world),
                max(10, px - 3),
            )
        curves = [(r.tr["t_s"], r.series("d_rel"), rgb) for r, rgb in sr.chart_runs]
        sr.chart.draw(cv.pil, cv.dr, float(run.tr["t_s"][k]), curves)
    # close-ups: frame, title, scale bar
    for name in INSETS:
        rect = lay.insets[name]
        xi, yi, wi, hi = rect
        view = sr.views_cache[name] if sr.views_cache else None
        title = INSET_TITLES[name]
        if name == "chute" and not bool(run.at("ejected", k)):
            title += " (stowed)"
        cv.text((xi + 8, yi + 6), title, hud.TEXT_RGB, px, outlined=True)
        if view is not None:
            ppm = framing.px_per_m(view.distance_m, hi, sr.fovy)
            if img is not None:
                hud.scale_bar(cv.dr, (xi + 10, yi + hi - 10), ppm, wi // 3, max(10, px - 3))
            cv.cover([xi + 6, yi + hi - 10 - px, xi + 10 + wi // 3 + 6 * px, yi + hi - 6])
        cv.outline(rect, BORDER_RGB, 2)
    # wide view: names beside the stages, ring radii
    main = cams["main"]
    _, _, mw, mh = lay.main
    for name in ("booster", "payload"):
        u, v, _ = framing.project(main, run.at(f"{name}_pos", k), mw, mh)
        if np.isfinite(u):
            cv.marker((float(u), float(v)), MARKER_RGB[name], MARKER_RADIUS_PX)
            cv.text((float(u) + 14, float(v) + 10), name, hud.TEXT_RGB, max(10, px - 3), True)
    c, _, e2 = sr.ring_plane(k, main)
    for i, r in enumerate(sr.rings_at(k)):
        u, v, _ = framing.project(main, c - r * e2, mw, mh)
        below = lay.chart[1] + lay.chart[3] + px  # not under the HUD or the chart
        if np.isfinite(u) and 0 <= u < mw and below <= v < mh:
            s = f"{r:g} m safe" if i == 0 else f"{r:g} m"
            rgb = hud.SAFE_RGB if i == 0 else hud.TEXT_RGB
            cv.text((float(u) + 4, float(v) - px), s, rgb, max(10, px - 4), True)
    return cv.result()
