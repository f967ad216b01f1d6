"""The automatic walking rig (thesis 5.6, made exact): motion -> ``Pose``.

Order of work, all vectorised over frames:
1. head arc length ``s(t)`` from the speed (``rig.speed``);
2. spine joints on the path at chord length behind each other (``rig.spine``);
3. footholds per leg and step cycle, stance feet planted, swing feet on an
   arc (``rig.gait``);
4. leg IK to the feet (``rig.ik``);
5. everything else rides rigidly on its attachment (antennae, maxillae, ...).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .anatomy import leg_joint_words
from .errors import RigInputError
from .gait import Gait, RigWarning, resolve_gait, swing_profile
from .ik import LegChains, solve_legs
from .params import CreatureParams, MotionParams
from .path import GroundPath
from .skeleton import Pose, Rig
from .speed import head_arc_length
from .spine import spine_on_path

__all__ = ["animate", "frame_times", "Walk"]

_UP = np.array([0.0, 1.0, 0.0])


def frame_times(fps: float, frames: tuple[int, int]) -> np.ndarray:
    """Time in seconds of each frame; frame 1 is at t = 0. Shape (F,)."""
    first, last = frames
    return (np.arange(first, last + 1) - 1) / fps


@dataclass(frozen=True)
class Walk:
    """Everything the walking rig derived, for inspection and tests."""

    pose: Pose
    path: GroundPath
    gait: Gait
    s_head: np.ndarray  # (F,)
    spine_arc: np.ndarray  # (F, S)
    phase: np.ndarray  # (F, L) step phase in cycles
    targets: np.ndarray  # (F, L, 3) foot targets


def animate(rig: Rig, creature: CreatureParams, motion: MotionParams, fps: float, frames: tuple[int, int]) -> Pose:
    """Pose of every joint at every frame of ``frames`` (first, last inclusive)."""
    if motion.master is not None or motion.blend is not None:
        from .blend import animate_blended  # rig.blend imports walk from here

        return animate_blended(rig, creature, motion, fps, frames)
    return walk(rig, creature, motion, fps, frames).pose


def walk(rig: Rig, creature: CreatureParams, motion: MotionParams, fps: float, frames: tuple[int, int]) -> Walk:
    """The walking rig with its intermediate results (see ``Walk``)."""
    path = GroundPath.from_params(motion.path)
    _check_turns(path, creature)
    times = frame_times(fps, frames)
    s_head = head_arc_length(motion.speed, times, start=motion.path.start)

    rest = rig.rest_positions
    spine_rest = rest[rig.spine]
    bones = np.linalg.norm(np.diff(spine_rest, axis=0), axis=1)
    spine_arc, spine_world = spine_on_path(path, s_head, bones, rig.ride_height)

    F, J = len(times), rig.n_joints
    world = np.tile(np.eye(4), (F, J, 1, 1))
    world[:, rig.spine] = spine_world
    world[:, 0] = _root_world(path, s_head)

    words = leg_joint_words(creature)
    chains = LegChains.from_rig(rig, words + ("foot",))
    gait = _gait(rig, creature, motion)
    offsets = gait.offsets(np.arange(len(rig.legs)) // 2, rig.leg_side)
    phase = gait.phase(s_head, offsets)
    _warn_skipped_swings(s_head, gait, fps)
    targets, contact = _foot_targets(rig, path, gait, phase, offsets)

    solved = solve_legs(chains, world[:, chains.hip_parent], targets)
    _warn_out_of_reach(rig, solved.overreach, frames[0])
    leg_world = _leg_view(world, rig.legs)
    leg_world[:, :, : solved.knee, :3, :3] = solved.proximal[:, :, None]
    leg_world[:, :, solved.knee :, :3, :3] = solved.distal[:, :, None]
    leg_world[..., :3, 3] = solved.positions
    if not np.shares_memory(leg_world, world):
        world[:, rig.legs] = leg_world

    _ride_rigidly(rig, world, solved=np.concatenate([[0], rig.spine, rig.legs.ravel()]))
    pose = Pose(world=world, contact=contact, fps=float(fps), frame_start=int(frames[0]))
    return Walk(pose, path, gait, s_head, spine_arc, phase, targets)


def _leg_view(world: np.ndarray, legs: np.ndarray) -> np.ndarray:
    """The leg joints of ``world`` as (F, L, K+1, 4, 4): a view when the rig
    stores its legs contiguously (as ``build_rig`` does), else a copy."""
    first = int(legs.flat[0]) if legs.size else 0
    if np.array_equal(legs.ravel(), np.arange(first, first + legs.size)):
        return world[:, first : first + legs.size].reshape(world.shape[0], *legs.shape, 4, 4)
    return world[:, legs]


def _check_turns(path: GroundPath, creature: CreatureParams) -> None:
    """Refuse turns so tight that the body would fold onto itself."""
    radius = path.min_turn_radius()
    limit = 0.5 * creature.body_width
    if radius < limit:
        raise RigInputError(
            ("motion", "path", "points"),
            f"the path turns with a radius of {radius:.4g} m, tighter than half the body width "
            f"({limit:.4g} m); move the points of the hairpin further apart",
        )


def _root_world(path: GroundPath, s_head: np.ndarray) -> np.ndarray:
    """The root: on the ground under the head tip, facing along the path. (F, 4, 4)."""
    out = np.tile(np.eye(4), (len(s_head), 1, 1))
    out[:, :3, 3], out[:, :3, :3] = path.point_and_frame(s_head)
    return out


def _gait(rig: Rig, creature: CreatureParams, motion: MotionParams) -> Gait:
    left = rig.legs[rig.leg_side > 0, 0]
    z = rig.rest_positions[left, 2]
    spacing = float(np.min(np.abs(np.diff(z)))) if len(z) > 1 else creature.length
    name = f"legs {rig.names[left[0]]!r} .." if len(left) else "legs"
    return resolve_gait(motion.gait, creature, spacing, name)


def _foot_targets(rig: Rig, path: GroundPath, gait: Gait, phase: np.ndarray, offsets: np.ndarray):
    """World foot targets (F, L, 3) and contact flags (F, L).

    Foothold ``n`` of a leg is its neutral (rest) foot position when the head is
    at mid-stance of cycle ``n``; a stance foot stays on its foothold.
    """
    rest = rig.rest_positions
    foot_rest = rest[rig.feet] - rest[rig.spine[0]]  # relative to the head tip, body frame
    cycle = np.floor(phase)
    frac = phase - cycle
    swing = gait.swing_fraction
    in_swing = frac < swing

    def foothold(n: np.ndarray) -> np.ndarray:
        """Foothold of cycle ``n`` (L, C) of each leg, shape (L, C, 3)."""
        s_mid = (n + 1.0 - gait.duty_factor / 2 - offsets[:, None]) * gait.stride  # head at mid-stance
        s_foot = s_mid + foot_rest[:, 2, None]
        point, frame = path.point_and_frame(s_foot)
        return point + frame[..., :, 0] * foot_rest[:, 0, None, None]

    # footholds change once per cycle: evaluate each (leg, cycle) once
    first = np.floor(phase.min(axis=0)).astype(int) - 1  # (L,)
    count = int((np.floor(phase.max(axis=0)).astype(int) - first).max()) + 1
    table = foothold(first[:, None] + np.arange(count)[None, :]).swapaxes(0, 1)  # (count, L, 3)
    k = cycle.astype(int) - first
    legs = np.arange(phase.shape[1])
    land, lift = table[k, legs], table[k - 1, legs]
    tau = np.where(in_swing, frac / swing, 1.0)
    progress, height = swing_profile(tau)
    targets = np.where(in_swing[..., None], lift + progress[..., None] * (land - lift), land)
    targets = targets + (gait.step_height * np.where(in_swing, height, 0.0))[..., None] * _UP
    return targets, ~in_swing


def _warn_skipped_swings(s_head: np.ndarray, gait: Gait, fps: float) -> None:
    """Warn when a swing lasts less than two frames: steps would be skipped."""
    if len(s_head) < 2:
        return
    per_frame = float(np.abs(np.diff(s_head)).max())
    swing = gait.swing_fraction * gait.stride
    if per_frame > swing / 2:
        warnings.warn(
            f"motion.speed: a swing lasts {swing / per_frame:.2g} frames at {fps:g} fps "
            f"(stride {gait.stride:.3g} m); feet will jump between frames: "
            "lower the speed, raise render.fps or lengthen gait.stride",
            RigWarning,
            stacklevel=3,
        )


def _warn_out_of_reach(rig: Rig, overreach: np.ndarray, first_frame: int) -> None:
    """One warning per leg whose foot target is out of reach in some frame."""
    for leg in np.flatnonzero(overreach.max(axis=0) > 1e-6):
        bad = np.flatnonzero(overreach[:, leg] > 1e-6)
        worst = overreach[bad, leg].max()
        warnings.warn(
            f"Leg {rig.names[rig.legs[leg, 0]]!r}: foot target out of reach in {len(bad)} frames "
            f"(first frame {bad[0] + first_frame}, short by up to {worst:.3g} m); "
            "lower gait.stride or raise creature.leg_length",
            RigWarning,
            stacklevel=3,
        )


def _ride_rigidly(rig: Rig, world: np.ndarray, solved: np.ndarray) -> None:
    """Pose every joint not yet solved rigidly with its nearest solved ancestor.

    ``world`` (F, J, 4, 4) is filled in place; parents come before children.
    """
    done = np.zeros(rig.n_joints, dtype=bool)
    done[solved] = True
    anchor = np.arange(rig.n_joints)
    for j in range(rig.n_joints):
        if not done[j]:
            anchor[j] = anchor[rig.parents[j]]
    todo = np.flatnonzero(~done)
    if len(todo) == 0:
        return
    a = anchor[todo]
    offset = np.linalg.inv(rig.rest_world[a]) @ rig.rest_world[todo]  # (n, 4, 4)
    world[:, todo] = world[:, a] @ offset[None]
