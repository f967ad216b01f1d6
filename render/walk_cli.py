"""``render-walk`` and ``render-turntable``: a shot to an EXR sequence plus a preview.

Usage::

    render-walk [config.yaml] [--frames A-B] [--force] [--no-preview] [--variant V]
    render-turntable [config.yaml] [same options]

With no config, the built-in default shot (``scenes/millipede_walk.yaml``) is
rendered. ``render-turntable`` is ``render-walk`` with ``camera.mode:
turntable`` and, unless ``--frames`` is given, frames 1 to
``camera.orbit_frames``, written as ``<output.name>_turntable.####.exr``. Both print where the time went.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from render.backend import VARIANTS, BackendError
from render.cli_common import UsageError, add_common_args, cli_main
from render.config import load_shot, rig_errors_in
from render.defaults import DEFAULT_SCENE
from render.film import write_contact_sheet, write_mp4
from render.sequence import plan_shot, render_sequence
from render.shot import CameraMode, Shot
from render.warn import one_line_warnings

__all__ = ["parse_frames", "walk_main", "turntable_main"]


def parse_frames(text: str) -> tuple[int, int]:
    """``"7"`` or ``"1-24"`` (also ``1:24``) to an inclusive ``(first, last)``.

    Raises
    ------
    UsageError
        If ``text`` is not one frame number or a rising range of them (>= 1).
    """
    parts = text.replace(":", "-").split("-")
    try:
        numbers = [int(p) for p in parts]
    except ValueError:
        numbers = []
    if len(numbers) not in (1, 2) or min(numbers, default=0) < 1 or numbers[-1] < numbers[0]:
        raise UsageError(f"--frames: expected a frame number or a range like 1-24 (frames count from 1), got {text!r}")
    return numbers[0], numbers[-1]


def _parser(prog: str, doc: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description=doc)
    p.add_argument("config", nargs="?", default=str(DEFAULT_SCENE), help="shot YAML (default: the built-in default shot)")
    p.add_argument("--frames", type=str, default=None, help="frames to render, e.g. 1-24 (default: render.frames)")
    p.add_argument("--force", action="store_true", help="re-render frames that are already finished on disk")
    p.add_argument("--no-preview", dest="preview", action="store_false", default=None,
                   help="do not write the MP4 and the contact sheet")
    p.add_argument("--variant", choices=VARIANTS, default=None, help="Mitsuba variant (default: render.variant)")
    return add_common_args(p)


def _turntable(shot: Shot, frames_given: bool) -> Shot:
    """The shot as a turntable; frames named ``<name>_turntable`` so the walk's stay."""
    camera = shot.camera.model_copy(update={"mode": CameraMode.TURNTABLE})
    render = shot.render
    if not frames_given:
        render = render.model_copy(update={"frames": (1, shot.camera.orbit_frames)})
    output = shot.output
    if shot.camera.mode is not CameraMode.TURNTABLE:
        output = output.model_copy(update={"name": f"{output.name}_turntable"})
    return shot.model_copy(update={"camera": camera, "render": render, "output": output})


def _run(argv, turntable: bool) -> int:
    prog = "render-turntable" if turntable else "render-walk"
    args = _parser(prog, __doc__.splitlines()[0]).parse_args(argv)
    shot_file = load_shot(args.config)
    shot = shot_file.shot
    if turntable:
        shot = _turntable(shot, frames_given=args.frames is not None)
    frames = None
    if args.frames is not None:
        first, last = parse_frames(args.frames)
        lo, hi = shot.render.frames
        if first < lo or last > hi:
            raise UsageError(f"--frames: {first}-{last} is outside the shot's frames {lo}-{hi} (render.frames)")
        frames = range(first, last + 1)
    with rig_errors_in(shot_file), one_line_warnings():
        plan = plan_shot(shot)
    try:
        report = render_sequence(plan, frames=frames, force=args.force, variant=args.variant)
    except BackendError as err:
        raise shot_file.error(("render", "variant"), str(err).split(": ", 1)[-1]) from err
    if report.skipped:
        print(f"{len(report.skipped)} frames already finished, skipped (--force renders them again)")
    if report.rendered:
        print(report.summary())
    preview = shot.output.preview if args.preview is None else args.preview
    out = Path(shot.output.dir)
    if preview and report.paths:
        mp4 = write_mp4(report.paths, out / f"{shot.output.name}.mp4", shot.render.fps)
        sheet = write_contact_sheet(report.paths, out / f"{shot.output.name}.contact.png")
        print(f"wrote {mp4} and {sheet}")
    print(f"frames in {out}/{shot.output.name}.####.exr")
    return 0


@cli_main
def walk_main(argv=None) -> int:
    """``render-walk``: the shot's walk as an EXR sequence and a preview."""
    return _run(argv, turntable=False)


@cli_main
def turntable_main(argv=None) -> int:
    """``render-turntable``: one orbit around the creature as an EXR sequence and a preview."""
    return _run(argv, turntable=True)


if __name__ == "__main__":
    sys.exit(walk_main())
