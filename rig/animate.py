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
"""

from __future__ import annotations

import numpy as np

from .blend import blend_poses, joint_weights
from .errors import RigInputError
from .keys import RigKeys
from .master import MasterRig
from .params import CreatureParams, MasterAnchor, MotionParams
from .skeleton import Pose, Rig, Side
from .walk import walk

__all__ = ["animate"]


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
    return blend_poses(rig, walked.pose, posed, joint_weights(rig, motion.blend, numbers, fps), creature)
