"""Encoding: MP4 through the ffmpeg inside the imageio-ffmpeg wheel, GIF through Pillow."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sepmj.core.errors import SepmjError


def write_video(path: Path, frames, fps: float, size: tuple[int, int], progress=None) -> int:
    """Encode frames (iterable of (H, W, 3) uint8) to .mp4 or .gif. Returns the count."""
    path = Path(path)
    n = 0
    if path.suffix.lower() == ".gif":
        from PIL import Image

        imgs = []
        for f in frames:
            imgs.append(Image.fromarray(f))
            n += 1
            if progress:
                progress(n)
        if not imgs:
            raise SepmjError("no frames to write")
        imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=1000 / fps, loop=0)
        return n
    if path.suffix.lower() != ".mp4":
        raise SepmjError(f"{path}: the video must be .mp4 or .gif")
    import imageio_ffmpeg

    w, h = size
    gen = imageio_ffmpeg.write_frames(
        str(path),
        (w, h),
        fps=fps,
        codec="libx264",
        pix_fmt_out="yuv420p",
        macro_block_size=1,
        quality=None,
        # superfast keeps encoding well under the rendering time on 2 cores; CRF 20 keeps
        # the HUD text and the thin lines sharp
        output_params=["-loglevel", "error", "-preset", "superfast", "-crf", "20"],
    )
    gen.send(None)
    try:
        for f in frames:
            gen.send(np.ascontiguousarray(f))
            n += 1
            if progress:
                progress(n)
    finally:
        gen.close()
    return n
