"""Spine on the path: every joint on the head's path, every bone rigid.

The head tip moves along the path by arc length; each following spine joint
sits on the path at exactly its bone's chord length behind the one before it
(the thesis's first attempt moved joints by arc length, and bones stretched).
"""

from __future__ import annotations

import numpy as np

from .path import GroundPath

__all__ = ["spine_on_path", "frames_from_points"]

_UP = np.array([0.0, 1.0, 0.0])


def spine_on_path(path: GroundPath, s_head: np.ndarray, bones: np.ndarray, ride_height: float):
    """Place the spine chain on ``path``.

    Parameters
    ----------
    s_head : array, shape (F,); head arc length per frame
    bones : array, shape (S-1,); rest bone lengths, head to tail
    ride_height : float; height of the spine above the path

    Returns
    -------
    arc : array, shape (F, S); arc length of each joint
    world : array, shape (F, S, 4, 4); joint to world, +Z forward along the body
    """
    arc = np.empty((len(s_head), len(bones) + 1))
    arc[:, 0] = s_head
    for k, bone in enumerate(bones):
        arc[:, k + 1] = path.chord_back(arc[:, k], bone)
    points = path.point(arc) + ride_height * _UP
    forward = points[:, :-1] - points[:, 1:]
    forward /= np.linalg.norm(forward, axis=-1, keepdims=True)
    forward = np.concatenate([forward, forward[:, -1:]], axis=1)  # the end joint: last bone's
    world = np.tile(np.eye(4), points.shape[:2] + (1, 1))
    world[..., :3, :3] = frames_from_points(forward)
    world[..., :3, 3] = points
    return arc, world


def frames_from_points(forward: np.ndarray) -> np.ndarray:
    """Body frames with columns (left, up, forward), shape (..., 3) -> (..., 3, 3).

    ``up`` is world Y made orthogonal to ``forward`` (no twist about the body).
    """
    up = _UP - forward[..., 1:2] * forward
    up /= np.linalg.norm(up, axis=-1, keepdims=True)
    return np.stack([np.cross(up, forward), up, forward], axis=-1)
