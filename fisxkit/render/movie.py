"""A movie from the rendered PNG frames: MP4 (H.264, through imageio-ffmpeg's bundled ffmpeg)
or GIF (through imageio and Pillow), chosen by the file's suffix."""
from __future__ import annotations

from pathlib import Path

SUFFIXES = (".mp4", ".gif")


def check_path(path):
    """The movie path, or a ValueError naming the suffixes that work."""
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise ValueError(f"movie {path}: expected a file name ending in {' or '.join(SUFFIXES)}")
    return path


def write(path, pngs, fps=25):
    """Write the images ``pngs`` (paths, in order) as a movie at ``path``."""
    import imageio.v2 as imageio

    path = check_path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".gif":
        imageio.mimsave(path, [imageio.imread(p) for p in pngs], duration=1000.0 / fps, loop=0)
        return path
    # H.264 in yuv420p needs even sizes: macro_block_size=2 pads odd ones by a pixel
    with imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=2,
                            ffmpeg_log_level="error") as w:
        for p in pngs:
            w.append_data(imageio.imread(p))
    return path
