"""Where things go on the frame: the wide view, three close-ups, HUD and chart."""

from __future__ import annotations

from dataclasses import dataclass

Rect = tuple[int, int, int, int]  # x, y (top left), width, height; pixels
INSETS = ("booster", "payload", "chute")
INSET_TITLES = {"booster": "BOOSTER", "payload": "PAYLOAD", "chute": "PARACHUTE"}


@dataclass(frozen=True)
class Layout:
    """Pixel rectangles of one panel (the whole frame, or half of a compare frame).

    Attributes:
        width, height: panel size, px.
        font_px: HUD text size, px.
        main: the wide view (x, y, w, h), beside or above the close-ups.
        insets: close-up rectangle per body (INSETS).
        hud: text panel, top left; chart: d_rel strip chart, top, right of the HUD.
        free: (left, top, right, bottom) fractions of the wide view not covered.
        sidebar_rgb: the colour around the close-ups.
    """

    width: int
    height: int
    font_px: int
    main: Rect
    insets: dict
    hud: Rect
    chart: Rect
    free: tuple[float, float, float, float]
    sidebar_rgb: tuple = (24, 28, 36)

    @classmethod
    def of(cls, width: int, height: int) -> Layout:
        """The layout for a panel of width x height pixels (designed at 1280 x 720).

        Landscape panels put the close-ups in a sidebar on the right; narrow ones
        (a compare frame's halves) in a row along the bottom.
        """
        s = min(width / 1280, height / 720)
        m = max(4, round(12 * s))
        font_px = max(11, round(17 * s))
        if width / height >= 1.4:
            ih = (height - 4 * m) // 3 // 2 * 2
            iw = min(int(ih * 16 / 9), width // 3) // 2 * 2
            ih = min(ih, int(iw * 9 / 16)) // 2 * 2
            x = width - m - iw
            main = (0, 0, (x - m) // 2 * 2, height)
            insets = {n: (x, m + i * (ih + m), iw, ih) for i, n in enumerate(INSETS)}
        else:
            iw = (width - 4 * m) // 3 // 2 * 2
            ih = int(iw * 9 / 16) // 2 * 2
            y = height - m - ih
            main = (0, 0, width, (y - m) // 2 * 2)
            insets = {n: (m + i * (iw + m), y, iw, ih) for i, n in enumerate(INSETS)}
        hud_w = min(max(round(400 * s), 22 * font_px), main[2] // 2)
        hud = (m, m, hud_w, round(font_px * 1.3 * 7 + 10))
        cx = hud[0] + hud[2] + m
        chart = (cx, m, max(60, main[2] - m - cx), max(hud[3], round(170 * s)))
        top = (chart[1] + chart[3] + m) / main[3]
        return cls(width, height, font_px, main, insets, hud, chart, (0.0, top, 1.0, 1.0))
