"""2-D overlay drawn on the frame with Pillow: HUD panel, strip chart, labels.

Colours and sizes are constants here so that tests can look for them.
"""

from __future__ import annotations

import functools

import numpy as np

PANEL_DIM = 0.35  # panel background: the picture behind, dimmed to this fraction
TEXT_RGB = (255, 255, 255)
SAFE_RGB = (235, 45, 45)  # the safe-distance line
CURVE_RGB = (90, 230, 255)  # d_rel of this run
OTHER_RGB = (255, 200, 80)  # d_rel of the other run (compare mode)
AXIS_RGB = (190, 190, 190)
WARN_RGB = (255, 90, 90)


@functools.lru_cache(maxsize=16)
def font(px: int):
    """Pillow's bundled TrueType font at px pixels (no system fonts needed)."""
    from PIL import ImageFont

    return ImageFont.load_default(size=max(9, int(px)))


def dim(img: np.ndarray, rect: tuple[int, int, int, int]) -> None:
    """Darken img (H, W, 3) uint8 in place inside rect (x, y, w, h), for legible text."""
    x, y, w, h = rect
    sub = img[y : y + h, x : x + w]
    sub[:] = (sub.astype(np.float32) * PANEL_DIM + 8).astype(np.uint8)


def text_block(dr, xy: tuple[int, int], lines: list[tuple[str, tuple]], px: int) -> None:
    """Lines of (text, rgb) from the top-left corner xy."""
    f = font(px)
    x, y = xy
    for s, rgb in lines:
        dr.text((x, y), s, fill=rgb, font=f)
        y += int(px * 1.3)


CHART_BG_RGB = (28, 32, 40)


class StripChart:
    """d_rel(t) against the safe line, in rect (x, y, w, h) of the frame.

    The axes, grid, labels and safe line are drawn once; `draw` pastes them
    and adds each run's curve up to the current time.

    Args:
        rect: (x, y, w, h), px.
        t_range_s: (t0, t1) of the time axis, s.
        safe_m: the safe distance, m; y_max_m: top of the d_rel axis, m.
        events: event name -> time, s, marked as ticks on the time axis.
        px: label text size, px.
    """

    def __init__(
        self, rect, t_range_s, safe_m: float, y_max_m: float, events: dict, px: int
    ) -> None:
        from PIL import Image, ImageDraw

        self.rect, self.t_range, self.y_max = rect, t_range_s, y_max_m
        x, y, w, h = rect
        self.x0, self.x1 = int(3.2 * px), w - int(0.6 * px)
        self.y0, self.y1 = int(1.5 * px), h - int(1.7 * px)
        bg = Image.new("RGB", (w, h), CHART_BG_RGB)
        dr = ImageDraw.Draw(bg)
        f = font(px)
        dr.text((4, 2), "d_rel (m) vs safe distance", fill=TEXT_RGB, font=f)
        step = nice_step(y_max_m)
        for v in np.arange(0, y_max_m + 1e-9, step):
            yy = float(self.Y(v))
            dr.line([(self.x0, yy), (self.x1, yy)], fill=(70, 70, 70), width=1)
            dr.text((4, yy - px / 2), f"{v:g}", fill=AXIS_RGB, font=f)
        t0, t1 = t_range_s
        for s in np.arange(np.ceil(t0), t1 + 1e-9, 1.0):
            dr.text((float(self.X(s)) - px / 3, self.y1 + 2), f"{s:g}", fill=AXIS_RGB, font=f)
        dr.text((self.x1 - 3 * px, self.y1 + 2), "t (s)", fill=AXIS_RGB, font=f)
        for tev in events.values():
            if t0 < tev <= t1:
                xx = float(self.X(tev))
                dr.line([(xx, self.y1 - 6), (xx, self.y1)], fill=AXIS_RGB, width=2)
        dr.line([(self.x0, self.y0), (self.x0, self.y1), (self.x1, self.y1)], fill=AXIS_RGB)
        self.y_safe = float(self.Y(safe_m))
        for xa in np.arange(self.x0, self.x1, 10):  # dashed
            dr.line(
                [(xa, self.y_safe), (min(xa + 6, self.x1), self.y_safe)], fill=SAFE_RGB, width=2
            )
        self.bg = bg

    def X(self, t):
        t0, t1 = self.t_range
        return self.x0 + (np.asarray(t) - t0) / max(t1 - t0, 1e-9) * (self.x1 - self.x0)

    def Y(self, d):
        return self.y1 - np.clip(np.asarray(d) / self.y_max, 0, 1) * (self.y1 - self.y0)

    def draw(self, pil, dr, t_now_s: float, curves: list) -> None:
        """Paste the chart on pil and draw curves [(t_s (T,), d_rel_m (T,), rgb)] to t_now_s."""
        x, y, _, _ = self.rect
        pil.paste(self.bg, (x, y))
        t0, t1 = self.t_range
        for t, d, rgb in curves:
            sel = (t >= t0) & (t <= min(t_now_s, t1) + 1e-9)
            if sel.sum() >= 2:
                xs, ys = x + self.X(t[sel]), y + self.Y(d[sel])
                pts = list(zip(xs.tolist(), ys.tolist(), strict=True))
                dr.line(pts, fill=rgb, width=3)
                cx, cy = pts[-1]
                dr.ellipse([cx - 4, cy - 4, cx + 4, cy + 4], fill=rgb)
        xn = x + float(self.X(min(max(t_now_s, t0), t1)))
        dr.line([(xn, y + self.y0), (xn, y + self.y1)], fill=(150, 150, 150), width=1)


def nice_step(span: float) -> float:
    """A 1-2-5 grid step giving 3 to 6 lines over span."""
    raw = span / 4
    mag = 10 ** np.floor(np.log10(raw))
    for m in (1, 2, 5, 10):
        if raw <= m * mag:
            return float(m * mag)
    return float(10 * mag)


def scale_bar(dr, xy: tuple[int, int], px_per_m: float, max_px: int, px: int) -> None:
    """A scale bar from xy (bottom-left), the longest 1-2-5 metres under max_px."""
    length = 10 ** np.floor(np.log10(max(max_px / px_per_m, 1e-3)))
    for m in (5, 2, 1):
        if m * length * px_per_m <= max_px:
            length *= m
            break
    n = int(round(length * px_per_m))
    x, y = xy
    dr.rectangle([x, y - 4, x + n, y], fill=TEXT_RGB)
    dr.rectangle([x + n // 2, y - 4, x + n, y], fill=(30, 30, 30), outline=TEXT_RGB)
    dr.text((x + n + 6, y - px + 1), f"{length:g} m", fill=TEXT_RGB, font=font(px))
