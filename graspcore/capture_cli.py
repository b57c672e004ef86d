"""The ``capture`` and ``track`` subcommands of the ``graspcore`` command line.

``graspcore capture IMAGE [--control-points K] [--scale M_PER_PX] [--method M] --json OUT``
writes the canonical B-spline JSON of the object's outline (metres, y up: see
:mod:`graspcore.capture` for the pixel-to-plane convention).

``graspcore track VIDEO [--scale M_PER_PX] [--control-points K] [--method M] --json OUT``
captures the object on the first frame, tracks it and writes one contour per frame
(``{"kind": "track", "frames": [{"frame": i, "contour": {...}}, ...], "lost_at": ...}``).

Bad input raises :class:`graspcore.errors.ContourError`; ``graspcore.cli.main`` turns it into
exit status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from graspcore.errors import ContourError


def _scale(args: argparse.Namespace) -> float:
    from graspcore.capture import check_scale

    return check_scale(args.scale)


def _read_image(path: str) -> bytes:
    from graspcore.capture import MAX_IMAGE_BYTES

    size = os.path.getsize(path)
    if size > MAX_IMAGE_BYTES:
        raise ContourError(f"the image file is too large ({size} bytes; the limit is {MAX_IMAGE_BYTES})")
    with open(path, "rb") as fh:
        return fh.read()


def cmd_capture(args: argparse.Namespace) -> int:
    """``graspcore capture``: image file to B-spline JSON."""
    from graspcore.capture import capture, decode_image

    scale = _scale(args)
    image = decode_image(_read_image(args.image))
    cap = capture(image, method=args.method, n_control=args.control_points, scale=scale)
    doc = cap.contour.to_dict()
    doc["source"] = {
        "image": os.path.basename(args.image),
        "width_px": cap.shape[1],
        "height_px": cap.shape[0],
        "scale_m_per_px": scale,
        "method": cap.method,
        "rms_px": round(cap.rms_px, 4),
        "max_error_px": round(cap.max_error_px, 4),
    }
    with open(args.json, "w", encoding="utf-8") as fh:
        json.dump(doc, fh, indent=2)
    c = cap.contour
    print(
        f"captured: {c.n_control} control points, fit rms {cap.rms_px:.3f} px (max {cap.max_error_px:.3f} px), "
        f"perimeter {c.perimeter:.6g} m at {scale:g} m/px -> {args.json}"
    )
    return 0


def cmd_track(args: argparse.Namespace) -> int:
    """``graspcore track``: video file to one contour per frame."""
    from graspcore.tracking import read_video_file, track_video

    scale = _scale(args)
    video = read_video_file(args.video)
    res = track_video(video.frames, method=args.method, n_control=args.control_points)
    # the frames may have been scaled down on reading: metres per decoded pixel
    doc = res.to_dict(scale / video.downscale)
    doc["source"] = {
        "video": os.path.basename(args.video),
        "frames_in_video": len(video.frames),
        "truncated": video.truncated,
        "fps": video.fps,
        "downscale": video.downscale,
    }
    with open(args.json, "w", encoding="utf-8") as fh:
        json.dump(doc, fh)
    if video.truncated:
        print(f"graspcore: note: only the first {len(video.frames)} frames were read", file=sys.stderr)
    lost = "" if res.lost_at is None else f"; track lost at frame {res.lost_at}"
    print(f"tracked {len(res.frames)} of {len(video.frames)} frames at {res.fps:.0f} frames/s{lost} -> {args.json}")
    return 0


def run(args: argparse.Namespace) -> int:
    """Run ``capture`` or ``track`` (``args.command``)."""
    return cmd_track(args) if args.command == "track" else cmd_capture(args)


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``capture`` and ``track`` to the subcommand parsers ``sub``."""
    # the values of graspcore.capture.DEFAULT_SCALE and METHODS (held together by a test),
    # written out so that building the parser does not import OpenCV and scipy
    DEFAULT_SCALE, METHODS = 1e-3, ("otsu", "adaptive", "edges", "grabcut")

    for name, target, helptext in (
        ("capture", "image", "outline of the object in a PNG/JPEG photo, as B-spline JSON"),
        ("track", "video", "follow the object through a video (MP4, AVI or a zip of frames)"),
    ):
        p = sub.add_parser(name, help=helptext)
        p.add_argument(target, help=f"{target} file")
        p.add_argument("--control-points", type=int, metavar="K", help="control points (default: from the residual)")
        p.add_argument(
            "--scale", type=float, default=DEFAULT_SCALE, metavar="M_PER_PX", help="metres per pixel (default 0.001)"
        )
        p.add_argument("--method", choices=METHODS, default="otsu", help="segmentation (default otsu)")
        p.add_argument("--json", metavar="OUT", required=True, help="write the result as JSON")
