"""Optional offscreen rendering of a simulation run to a video file.

MuJoCo picks its OpenGL backend when ``mujoco`` is first imported, from the environment
variable ``MUJOCO_GL`` (``egl`` or ``osmesa`` for headless machines). Call
:func:`sim.prefer_offscreen_gl` before anything imports ``mujoco`` to default it to a
headless backend. Without a working context, :class:`VideoRecorder` raises
:class:`RenderUnavailable` (a ``WireplanError``) naming the backend, so a caller can print a
notice and go on without video.

Formats: ``.gif`` is written with Pillow (a matplotlib dependency, always present);
``.mp4`` needs the ``ffmpeg`` program on the PATH.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import mujoco
import numpy as np

from planner.errors import WireplanError

#: The video formats :class:`VideoRecorder` writes (file name suffixes).
VIDEO_SUFFIXES = (".gif", ".mp4")


class RenderUnavailable(WireplanError):
    """No offscreen OpenGL context, or no encoder for the requested video format."""


class VideoRecorder:
    """Render frames of ``model`` at ``fps`` (simulated time) from ``camera`` into ``path``.

    Call :meth:`capture` after every physics advance (it renders only when a frame is
    due), then :meth:`close` to encode the file.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        path: str | Path,
        *,
        fps: float = 30.0,
        width: int = 960,
        height: int = 540,
        camera: str = "top",
    ):
        self.path = Path(path)
        suffix = self.path.suffix.lower()
        if suffix not in VIDEO_SUFFIXES:
            raise ValueError(f"video file must end in .gif or .mp4, got {self.path.name!r}")
        if suffix == ".mp4" and shutil.which("ffmpeg") is None:
            raise RenderUnavailable("writing .mp4 needs the ffmpeg program on the PATH; use a .gif file instead")
        if not fps > 0:
            raise ValueError(f"fps must be positive, got {fps!r}")
        backend = os.environ.get("MUJOCO_GL", "<unset>")
        try:
            self._renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as exc:  # noqa: BLE001 - every GL failure means the same thing to the caller
            raise RenderUnavailable(
                f"no offscreen OpenGL context (MUJOCO_GL={backend}): {exc}; set MUJOCO_GL=egl or MUJOCO_GL=osmesa"
            ) from exc
        self.fps = float(fps)
        self.camera = camera
        self.frames: list[np.ndarray] = []
        self._next_time = 0.0

    def capture(self, data: mujoco.MjData) -> None:
        """Render a frame if one is due at ``data.time``."""
        if data.time + 1e-12 < self._next_time:
            return
        self._renderer.update_scene(data, camera=self.camera)
        self.frames.append(self._renderer.render().copy())
        self._next_time += 1.0 / self.fps

    def close(self) -> Path | None:
        """Encode the frames (if any) to :attr:`path`; return it (None without frames)."""
        self._renderer.close()
        if not self.frames:
            return None
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.suffix.lower() == ".gif":
            from PIL import Image

            images = [Image.fromarray(f) for f in self.frames]
            images[0].save(
                self.path, save_all=True, append_images=images[1:], loop=0, duration=max(20, round(1000 / self.fps))
            )
        else:
            h, w, _ = self.frames[0].shape
            cmd = [
                "ffmpeg",
                "-y",
                "-loglevel",
                "error",
                "-f",
                "rawvideo",
                "-pix_fmt",
                "rgb24",
                "-s",
                f"{w}x{h}",
                "-r",
                f"{self.fps:g}",
                "-i",
                "-",
                "-pix_fmt",
                "yuv420p",
                str(self.path),
            ]
            proc = subprocess.run(cmd, input=b"".join(f.tobytes() for f in self.frames), capture_output=True)
            if proc.returncode != 0:
                raise RenderUnavailable(f"ffmpeg failed ({proc.returncode}): {proc.stderr.decode(errors='replace')}")
        return self.path
