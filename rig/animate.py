"""``animate()``: the binding rig's pose from the rig that drives it (DESIGN.md, part 7).

- Neither ``motion.master`` nor ``motion.blend``: the walking rig
  (:func:`rig.walk.walk`).
- ``motion.master`` alone: the master rig (:class:`rig.master.MasterRig`) posed
  by its keys, in a space that rides on the walking rig's root
  (``anchor: walk``) or sits at the world origin (``anchor: world``).
- ``motion.master`` and ``motion.blend``: both rigs, blended joint by joint
  with keyed weights (:func:`rig.blend.blend_poses`).

This module only picks and composes; each rig lives in its own module, and
none of them imports this one.

A long shot is posed in chunks of frames (:func:`animate_chunks`): the walk
is planned once for the whole shot (:func:`rig.walk.plan_walk`) and each
chunk is evaluated from the plan, so the chunks put together equal
:func:`animate`'s pose, and memory does not grow with the shot.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from .blend import blend_poses, joint_weights
from .errors import RigInputError
from .keys import RigKeys
from .master import MasterRig
from .params import CreatureParams, MasterAnchor, MotionParams
from .skeleton import Pose, Rig, Side
from .walk import plan_walk, walk, walk_chunks

__all__ = ["CHUNK_FRAMES", "animate", "animate_chunks"]

CHUNK_FRAMES = 32
"""Frames posed at once by :func:`animate_chunks` by default: a 750-leg millipede's chunk is about 60 MB."""


def animate(rig: Rig, creature: CreatureParams, motion: MotionParams, fps: float, frames: tuple[int, int]) -> Pose:
    """Pose of every joint at every frame of ``frames`` (first, last inclusive).

    Raises
    ------
    RigInputError
        ``motion.blend`` without ``motion.master``, or any error of the rig
        that drives the pose.
    """
    if motion.master is None and motion.blend is None:
        return walk(rig, creature, motion, fps, frames).pose
    if motion.master is None:
        raise RigInputError(("motion", "blend"), "blending needs a master rig: add motion.master")
    master = MasterRig.from_params(rig, creature, motion.master)
    keys = RigKeys.from_params(master.controls, motion.master.keys, fps)
    if motion.master.mirror is not None:
        keys = keys.mirrored(Side.LEFT if motion.master.mirror == "left" else Side.RIGHT)
    on_walk = motion.master.anchor is MasterAnchor.WALK
    walked = walk(rig, creature, motion, fps, frames) if motion.blend or on_walk else None
    anchor = walked.pose.world[:, np.flatnonzero(rig.parents < 0)[0]] if on_walk else None
    posed = master.pose(keys, frames, fps, anchor)
    if motion.blend is None:
        return posed
    numbers = np.arange(frames[0], frames[1] + 1)
    return blend_poses(rig, walked.pose, posed, joint_weights(rig, motion.blend, numbers, fps))


def animate_chunks(rig: Rig, creature: CreatureParams, motion: MotionParams, fps: float, frames: tuple[int, int],
                   chunk: int = CHUNK_FRAMES) -> Iterator[Pose]:
    """:func:`animate`'s pose ``chunk`` frames at a time, in order (the last chunk may be shorter).

    Raises
    ------
    RigInputError
        As :func:`animate` (before the first chunk).
    """
    if motion.master is None and motion.blend is None:
        yield from walk_chunks(plan_walk(rig, creature, motion, fps, frames), chunk)
        return
    if motion.master is None:
        raise RigInputError(("motion", "blend"), "blending needs a master rig: add motion.master")
    master = MasterRig.from_params(rig, creature, motion.master)
    keys = RigKeys.from_params(master.controls, motion.master.keys, fps)
    if motion.master.mirror is not None:
        keys = keys.mirrored(Side.LEFT if motion.master.mirror == "left" else Side.RIGHT)
    on_walk = motion.master.anchor is MasterAnchor.WALK
    walked = walk_chunks(plan_walk(rig, creature, motion, fps, frames), chunk) if motion.blend or on_walk else None
    root = np.flatnonzero(rig.parents < 0)[0]
    for a in range(frames[0], frames[1] + 1, chunk):
        part = (a, min(a + chunk - 1, frames[1]))
        walk_pose = next(walked) if walked is not None else None
        posed = master.pose(keys, part, fps, walk_pose.world[:, root] if on_walk else None)
        if motion.blend is None:
            yield posed
        else:
            numbers = np.arange(part[0], part[1] + 1)
            yield blend_poses(rig, walk_pose, posed, joint_weights(rig, motion.blend, numbers, fps))
    if walked is not None:
        next(walked, None)  # let the walk give its warnings
