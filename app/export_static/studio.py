"""Recording a scene into a ``.viser`` file: a headless viser server, its scene serializer, a
clock, camera moves and an on-screen caption.

The viser client plays such a file back offline (``viewer/index.html?playbackPath=FILE``), but
a recording holds the scene only, not the GUI panel; so every text a lesson shows is a scene
label: a caption band across the bottom of the view (a heading, the step's text and a bar
that fills while the step lasts), placed in the camera's own view plane so it reads the same
from the top view and from an oblique one.

The server binds 127.0.0.1 on a free port; no browser connects to it while recording.
"""

from __future__ import annotations

import contextlib
import io
import math
import re
import socket
import textwrap
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import viser
import viser.transforms as vtf
from viser import _messages

from graspcore._types import FloatArray

READ_SECONDS_PER_WORD = 0.25  # a slow reading pace: a class reads the step, then looks at the picture
MIN_READ_SECONDS = 4.0
FPS = 30.0  # frames per second of the animations
BAR_HZ = 4.0  # updates per second of the caption's time bar while a step is held
ASPECT = 1.6  # the window shape cameras are framed for (16:10)
NARROW_ASPECT = 1.3  # captions are wrapped to fit a window this narrow
BAND = 0.34  # fraction of the view height the caption band takes at the bottom
FOV = math.radians(30.0)
BODY_FONT = 0.027  # caption font heights as fractions of the view height
HEADER_FONT = 0.034
LINE_SPACING = 1.3  # label line pitch in font heights (measured on the client's system font)
CHAR_WIDTH = (
    0.48  # average advance of a caption character in font heights (0.41 measured in Chromium; wider fonts elsewhere)
)
BAR_RGB = (232, 89, 12)
BAR_BACK_RGB = (225, 225, 225)


def reading_time(*texts: str) -> float:
    """Seconds a step's text stays on screen: :data:`READ_SECONDS_PER_WORD` per word, at
    least :data:`MIN_READ_SECONDS`."""
    words = sum(len(plain_text(t).split()) for t in texts)
    return max(MIN_READ_SECONDS, READ_SECONDS_PER_WORD * words)


def plain_text(markdown: str) -> str:
    """A tour text's markdown as plain text: emphasis markers dropped, paragraphs on new lines."""
    text = re.sub(r"\*+|(?<!\w)_|_(?!\w)", "", markdown)
    return re.sub(r"\n\s*\n", "\n", text).strip()


def wrap(text: str, width: int) -> list[str]:
    """Lines of at most ``width`` characters (paragraphs kept)."""
    lines: list[str] = []
    for para in plain_text(text).split("\n"):
        lines += textwrap.wrap(para, width=max(10, width), break_on_hyphens=False) or [""]
    return lines


def _unit(v: FloatArray) -> FloatArray:
    return v / max(float(np.linalg.norm(v)), 1e-12)


@dataclass(frozen=True)
class Camera:
    """A camera pose in world coordinates: position, look-at point, up direction, vertical fov."""

    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    up: tuple[float, float, float]
    fov: float = FOV

    @classmethod
    def top(cls, lo: tuple[float, float], hi: tuple[float, float], margin: float = 0.07) -> Camera:
        """Looking down (−z, +y up) at the box ``lo``–``hi`` of the z = 0 plane, which fills the
        view above the caption band."""
        w = hi[0] - lo[0] + 2 * margin
        h = hi[1] - lo[1] + 2 * margin
        view_h = max(h / (1.0 - BAND), w / ASPECT)
        cx = 0.5 * (lo[0] + hi[0])
        cy = hi[1] + margin - 0.5 * view_h  # the box hugs the top; the band is below it
        dist = 0.5 * view_h / math.tan(0.5 * FOV)
        return cls((cx, cy, dist), (cx, cy, 0.0), (0.0, 1.0, 0.0), FOV)

    @classmethod
    def oblique(
        cls, look: tuple[float, float, float], offset: tuple[float, float, float], up: tuple[float, float, float]
    ) -> Camera:
        """Looking at ``look`` from ``look + offset``, shifted down so ``look`` sits at the centre
        of the part of the view above the caption band."""
        c = cls(tuple(np.add(look, offset)), look, up, FOV)  # type: ignore[arg-type]
        _, _, up_c, half_h = c.basis()
        shift = -up_c * half_h * BAND
        return cls(
            tuple(float(v) for v in np.add(c.position, shift)),  # type: ignore[arg-type]
            tuple(float(v) for v in np.add(c.look_at, shift)),  # type: ignore[arg-type]
            up,
            FOV,
        )

    def basis(self) -> tuple[FloatArray, FloatArray, FloatArray, float]:
        """Forward, right and screen-up unit vectors, and the half height of the view at the
        look-at distance."""
        pos, look = np.asarray(self.position, float), np.asarray(self.look_at, float)
        fwd = _unit(look - pos)
        right = np.cross(fwd, np.asarray(self.up, float))
        if np.linalg.norm(right) < 1e-9:  # looking along the up direction
            right = np.cross(fwd, np.array([0.0, 1.0, 0.0]))
        right = _unit(right)
        up_c = np.cross(right, fwd)
        half_h = float(np.linalg.norm(look - pos)) * math.tan(0.5 * self.fov)
        return fwd, right, up_c, half_h


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """viser prints a banner when a server starts and a line when it stops."""
    with contextlib.redirect_stdout(io.StringIO()):
        yield


def free_port() -> int:
    """A free TCP port on 127.0.0.1."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Studio:
    """One recording: a headless viser server whose scene messages are serialized with the
    time at which they were sent (see the module docstring).

    Use as a context manager, or call :meth:`close`. The clock only moves in :meth:`sleep`,
    :meth:`hold` and :meth:`read`, never with the wall clock, so recording takes as long as the
    computation does and playback runs at the recorded pace.
    """

    def __init__(self) -> None:
        with _quiet():
            self.server = viser.ViserServer(host="127.0.0.1", port=free_port(), label="grasp-explorer", verbose=False)
        self.scene = self.server.scene
        self._serializer = self.server.get_scene_serializer()
        self.time = 0.0
        self.camera: Camera | None = None
        self._closed = False
        self.scene.set_up_direction("+y")
        self._caption_root = self.scene.add_frame("/caption", show_axes=False)
        self._header = self.scene.add_label("/caption/header", " ", font_size_mode="scene", anchor="top-center")
        self._body = self.scene.add_label("/caption/body", " ", font_size_mode="scene", anchor="top-center")
        self._bar_back = self.scene.add_box("/caption/bar_back", color=BAR_BACK_RGB, dimensions=(1.0, 1.0, 1.0))
        self._bar = self.scene.add_box("/caption/bar", color=BAR_RGB, dimensions=(1.0, 1.0, 1.0))
        self._bar_width = 1.0
        self._bar_height = 0.01
        self._bar_y = 0.0
        self._texts = ("", "")

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> Studio:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            with _quiet():
                self.server.stop()

    def finish(self) -> bytes:
        """The recording (zstd-compressed msgpack, viser's ``.viser`` format); stops the server."""
        data = self._serializer.serialize()
        self.close()
        return data

    # ------------------------------------------------------------------ time
    def sleep(self, seconds: float) -> None:
        """Advance the recording clock."""
        if seconds > 0:
            self._serializer.insert_sleep(float(seconds))
            self.time += float(seconds)

    def hold(self, seconds: float, start: float = 0.0) -> None:
        """Keep the scene for ``seconds`` while the caption's bar fills from ``start`` to full."""
        steps = max(1, round(seconds * BAR_HZ))
        for k in range(steps + 1):
            self._set_bar(start + (1.0 - start) * k / steps)
            if k < steps:
                self.sleep(seconds / steps)

    def progress(self, fraction: float) -> None:
        """Set the caption's bar (0 empty, 1 full), e.g. while an animation plays."""
        self._set_bar(fraction)

    def read(self, header: str, body: str = "", extra: float = 0.0) -> float:
        """Show a caption and hold it for its reading time (plus ``extra`` seconds); returns
        the time held."""
        self.caption(header, body)
        t = reading_time(header, body) + extra
        self.hold(t)
        return t

    # ------------------------------------------------------------------ camera
    def set_camera(self, cam: Camera) -> None:
        """Move the viewer's camera (the first camera is also the one "reset view" returns to)
        and re-place the caption band in its view."""
        ws = self.server._websock_server  # the broadcast that the serializer records
        initials = (True, False) if self.camera is None else (False,)
        for initial in initials:
            # up first: the client keeps the camera position when it re-orients the up direction
            ws.queue_message(_messages.SetCameraUpDirectionMessage(cam.up, initial=initial))
            ws.queue_message(_messages.SetCameraFovMessage(float(cam.fov), initial=initial))
            ws.queue_message(_messages.SetCameraLookAtMessage(cam.look_at, initial=initial))
            ws.queue_message(_messages.SetCameraPositionMessage(cam.position, initial=initial))
        self.camera = cam
        self._place_caption()

    def _place_caption(self) -> None:
        cam = self.camera
        if cam is None:
            return
        fwd, right, up_c, half_h = cam.basis()
        view_h = 2 * half_h
        band_top = np.asarray(cam.look_at, float) + up_c * (-half_h + BAND * view_h)
        rot = np.stack([right, up_c, -fwd], axis=1)
        self._caption_root.position = np.asarray(band_top - fwd * 0.02 * view_h, dtype=np.float64)
        self._caption_root.wxyz = np.asarray(vtf.SO3.from_matrix(rot).wxyz, dtype=np.float64)
        self._view_h = view_h
        self._layout()

    # ------------------------------------------------------------------ caption
    def caption(self, header: str, body: str = "") -> None:
        """Set the caption's heading and text (markdown emphasis is dropped)."""
        self._texts = (header, body)
        self._layout()

    def _layout(self) -> None:
        if self.camera is None:
            return
        header, body = self._texts
        v = self._view_h
        width = 0.94 * v * NARROW_ASPECT
        head_font = HEADER_FONT * v
        room = BAND * v - 0.03 * v - head_font * LINE_SPACING - 0.05 * v  # below the heading, above the bar
        font = BODY_FONT * v
        lines = wrap(body, int(width / (CHAR_WIDTH * font))) if body else []
        while lines and len(lines) * font * LINE_SPACING > room and font > 0.4 * BODY_FONT * v:
            font *= 0.92
            lines = wrap(body, int(width / (CHAR_WIDTH * font)))
        head_lines = wrap(header, int(width / (CHAR_WIDTH * head_font))) or [" "]
        self._header.text = "\n".join(head_lines[:2])
        self._header.font_scene_height = head_font
        self._header.position = (0.0, -0.02 * v, 0.0)
        self._body.text = "\n".join(lines) if lines else " "
        self._body.font_scene_height = font
        self._body.position = (0.0, -0.02 * v - head_font * LINE_SPACING * min(len(head_lines), 2) - 0.01 * v, 0.0)
        self._body.visible = bool(lines)
        self._bar_width = 0.9 * v * NARROW_ASPECT
        self._bar_height = 0.008 * v
        self._bar_y = -BAND * v + 0.035 * v
        self._bar_back.scale = (self._bar_width, self._bar_height, 0.001 * v)
        self._bar_back.position = (0.0, self._bar_y, -0.001 * v)
        self._set_bar(0.0)

    def _set_bar(self, fraction: float) -> None:
        f = float(np.clip(fraction, 0.0, 1.0))
        w = max(f, 1e-3) * self._bar_width
        self._bar.scale = (w, self._bar_height * 1.6, 0.002 * getattr(self, "_view_h", 1.0))
        self._bar.position = (-0.5 * self._bar_width + 0.5 * w, self._bar_y, 0.0)

    def hide_caption(self) -> None:
        self._caption_root.visible = False

    def show_caption(self) -> None:
        self._caption_root.visible = True
