"""``walkopt view --video FILE.mp4|FILE.gif``: the playback rendered frame by frame in the real
headless Chromium (the exported page, paused and sought to each frame time, screenshot), encoded
with imageio-ffmpeg (MP4, H.264) or Pillow (GIF)."""

from __future__ import annotations

import io
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from walkopt.simulation.progress import progress_bar
from walkopt.viz.browser import Browser
from walkopt.viz.meshcat_scene import Playback, SceneOptions, save_html
from walkopt.wholebody.robot import Humanoid


def frame_times(duration_s: float, fps: float) -> np.ndarray:
    """Frame times [s] from 0 to ``duration_s`` included, at ``fps``."""
    n = int(np.floor(duration_s * fps + 1e-6)) + 1
    return np.arange(n) / fps


def render_frames(
    html: Path,
    fps: float,
    width: int,
    height: int,
    progress: Callable[[str], None] = print,
):
    """Yield (H, W, 3) uint8 frames of the page ``html`` at ``fps`` over its timeline."""
    from PIL import Image

    with Browser(width, height) as b:
        b.open(Path(html).resolve().as_uri())
        b.wait_until_ready()
        b.prepare()
        times = frame_times(b.duration(), fps)
        progress(f"[view] video: {len(times)} frames at {fps:g} Hz, {width}x{height}")
        with progress_bar(len(times), "video", unit="frame") as bar:
            for t in times:
                b.seek(float(t))
                img = Image.open(io.BytesIO(b.driver.get_screenshot_as_png())).convert("RGB")
                if img.size != (width, height):
                    img = img.resize((width, height))
                bar.update()
                yield np.asarray(img)


def record_video(
    playbacks: list[Playback],
    humanoid: Humanoid,
    path: Path,
    options: SceneOptions | None = None,
    fps: float = 10.0,
    width: int = 800,
    height: int = 450,
    progress: Callable[[str], None] = print,
) -> int:
    """Render ``playbacks`` to ``path`` (``.mp4`` or ``.gif``); returns the number of frames."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="walkopt-video-") as tmp:
        html = save_html(playbacks, humanoid, Path(tmp) / "playback.html", progress, options)
        frames = render_frames(html, fps, width, height, progress)
        if path.suffix.lower() == ".gif":
            return _write_gif(frames, path, fps)
        return _write_mp4(frames, path, fps, width, height)


def _write_gif(frames, path: Path, fps: float) -> int:
    from PIL import Image

    images = [Image.fromarray(f).quantize(colors=255, dither=Image.Dither.NONE) for f in frames]
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        duration=int(round(1000 / fps)),
        loop=0,
        optimize=False,
        disposal=1,
    )
    return len(images)


def _write_mp4(frames, path: Path, fps: float, width: int, height: int) -> int:
    import imageio_ffmpeg

    writer = imageio_ffmpeg.write_frames(
        str(path),
        (width, height),
        fps=fps,
        codec="libx264",
        pix_fmt_out="yuv420p",
        macro_block_size=2,
        ffmpeg_log_level="error",
    )
    writer.send(None)
    n = 0
    try:
        for f in frames:
            writer.send(np.ascontiguousarray(f))
            n += 1
    finally:
        writer.close()
    return n


def count_frames(path: Path) -> int:
    """Frames in a video file written by :func:`record_video`."""
    path = Path(path)
    if path.suffix.lower() == ".gif":
        from PIL import Image

        with Image.open(path) as im:
            return im.n_frames
    import imageio_ffmpeg

    return imageio_ffmpeg.count_frames_and_secs(str(path))[0]
