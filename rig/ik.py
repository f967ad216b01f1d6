"""Leg IK, vectorised over all legs and frames (thesis section 2 joint behaviour).

A leg is solved in three rotations, all rigid, so bone lengths never change:

1. the coxa swings the whole leg back and forth about the body's vertical
   axis (yaw) until the leg's vertical plane contains the foot target;
2. the proximal joints (coxa, trochanter) lift as one group about the hip;
3. the distal joints (femur .. pretarsus) bend down as one group about the
   knee, so that the foot tip reaches the target (a two-bone solve on the
   virtual bones hip->knee and knee->foot, knee kept up).

A target beyond reach is approached as closely as the chain allows and
reported per leg.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .anatomy import PROXIMAL_WORDS
from .skeleton import Rig

__all__ = ["LegChains", "solve_legs"]

_UP = np.array([0.0, 1.0, 0.0])
_REACH_MARGIN = 1e-9


@dataclass(frozen=True)
class LegChains:
    """Rest geometry of every leg in its hip frame.

    hip_parent : (L,) spine joint carrying each leg
    hip_offset : (L, 3) coxa position in the parent's frame
    chain : (L, K+1, 3) joint positions relative to the coxa, rest frame
    knee : int; index in the chain of the first distal joint
    plane_r : (L, 3) horizontal unit direction of the rest leg plane
    """

    hip_parent: np.ndarray
    hip_offset: np.ndarray
    chain: np.ndarray
    knee: int
    plane_r: np.ndarray

    @classmethod
    def from_rig(cls, rig: Rig, leg_words: tuple[str, ...]) -> "LegChains":
        rest = rig.rest_positions
        coxa = rig.legs[:, 0]
        parent = rig.parents[coxa]
        chain = rest[rig.legs] - rest[coxa][:, None]
        reach = chain[:, -1] * np.array([1.0, 0.0, 1.0])
        plane_r = reach / np.linalg.norm(reach, axis=-1, keepdims=True)
        knee = sum(1 for w in leg_words if w in PROXIMAL_WORDS)
        return cls(parent, rest[coxa] - rest[parent], chain, knee, plane_r)


def _axis_rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices about unit ``axis`` (..., 3) by ``angle`` (...), (..., 3, 3)."""
    x, y, z = axis[..., 0], axis[..., 1], axis[..., 2]
    c, s = np.cos(angle), np.sin(angle)
    C = 1.0 - c
    return np.stack(
        [
            np.stack([c + x * x * C, x * y * C - z * s, x * z * C + y * s], -1),
            np.stack([y * x * C + z * s, c + y * y * C, y * z * C - x * s], -1),
            np.stack([z * x * C - y * s, z * y * C + x * s, c + z * z * C], -1),
        ],
        -2,
    )


def solve_legs(legs: LegChains, spine_world: np.ndarray, targets: np.ndarray):
    """Solve every leg to its foot target.

    Parameters
    ----------
    spine_world : array, shape (F, L, 4, 4); world transform of each leg's parent
    targets : array, shape (F, L, 3); world foot targets

    Returns
    -------
    positions : array, shape (F, L, K+1, 3); world joint positions
    rotations : array, shape (F, L, K+1, 3, 3); joint to world rotations
    overreach : array, shape (F, L); metres by which the target is out of reach
        (0 where reachable)
    """
    R_body = spine_world[..., :3, :3]
    hip = spine_world[..., :3, 3] + np.einsum("flij,lj->fli", R_body, legs.hip_offset)
    t = np.einsum("flji,flj->fli", R_body, targets - hip)  # target in the hip frame

    # 1. coxa yaw about the vertical: bring the rest plane onto the target
    r0 = legs.plane_r[None]
    t_h = t * np.array([1.0, 0.0, 1.0])
    r_t = t_h / np.maximum(np.linalg.norm(t_h, axis=-1, keepdims=True), 1e-15)
    yaw = np.arctan2(np.cross(r0, r_t)[..., 1], np.sum(r0 * r_t, axis=-1))
    R_yaw = _axis_rotation(np.broadcast_to(_UP, yaw.shape + (3,)), yaw)

    # 2-3. two-bone solve in the leg plane (coordinates r outwards, y up)
    k = legs.knee
    knee0, foot0 = legs.chain[:, k], legs.chain[:, -1]
    plane = lambda v: np.stack([np.sum(v * legs.plane_r, -1), v[..., 1]], -1)  # noqa: E731
    K0, F0 = plane(knee0), plane(foot0)  # (L, 2)
    a = np.linalg.norm(K0, axis=-1)
    b = np.linalg.norm(F0 - K0, axis=-1)
    T = np.stack([np.sum(t * r_t, -1), t[..., 1]], -1)  # (F, L, 2)
    dist = np.linalg.norm(T, axis=-1)
    lo, hi = np.abs(a - b) + _REACH_MARGIN, a + b - _REACH_MARGIN
    D = np.clip(dist, lo, hi)
    overreach = np.maximum(dist - hi, 0.0) + np.maximum(lo - dist, 0.0)
    cos_hip = np.clip((a * a + D * D - b * b) / (2 * a * D), -1.0, 1.0)
    ang_T = np.arctan2(T[..., 1], T[..., 0])
    ang_K = ang_T + np.arccos(cos_hip)  # knee above the hip-foot line
    K = a[..., None] * np.stack([np.cos(ang_K), np.sin(ang_K)], -1)
    lift = ang_K - _angle(K0)
    bend = _angle(T - K) - _angle(F0 - K0)

    axis = np.cross(legs.plane_r, _UP)  # rotating plane_r towards up
    R_lift = _axis_rotation(np.broadcast_to(axis, lift.shape + (3,)), lift)
    R_bend = _axis_rotation(np.broadcast_to(axis, bend.shape + (3,)), bend)

    chain = legs.chain  # (L, K+1, 3)
    prox = np.einsum("flij,lkj->flki", R_lift, chain[:, :k])
    knee_pos = np.einsum("flij,lj->fli", R_lift, knee0)
    dist_part = knee_pos[:, :, None] + np.einsum("flij,lkj->flki", R_bend, chain[:, k:] - knee0[:, None])
    local = np.concatenate([prox, dist_part], axis=2)
    R_hip = R_body @ R_yaw
    positions = hip[:, :, None] + np.einsum("flij,flkj->flki", R_hip, local)
    n_joints = chain.shape[1]
    group = np.concatenate([np.repeat((R_hip @ R_lift)[:, :, None], k, 2), np.repeat((R_hip @ R_bend)[:, :, None], n_joints - k, 2)], 2)
    return positions, group, overreach


def _angle(v: np.ndarray) -> np.ndarray:
    """Angle of 2-D vectors (..., 2) from the r axis towards up, (...)."""
    return np.arctan2(v[..., 1], v[..., 0])
