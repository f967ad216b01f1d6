"""The pose cache ``pose.npz`` (DESIGN.md): a walk anyone can check from one file.

Keys: ``joint_names`` (J,), ``parents`` (J,) int (-1 for root), ``rest_local``
(J,4,4), ``world`` (F,J,4,4), ``fps``, ``frame_start``, ``feet`` (L,) joint
index of each foot tip, ``leg_side`` (L,) (+1 left, -1 right),
``leg_segment`` (L,), ``contact`` (F,L) bool, ``body_length``.
"""

from __future__ import annotations

import os
import zipfile
import zlib
from pathlib import Path

import numpy as np

from .atomic_files import atomic_path
from .skeleton import Pose, Rig

__all__ = ["POSE_CACHE_KEYS", "PoseCacheError", "write_pose_cache", "read_pose_cache", "pose_cache_arrays"]


class PoseCacheError(ValueError):
    """A file that is not a readable pose cache; ``str()`` is one line naming the file."""

POSE_CACHE_KEYS = (
    "joint_names", "parents", "rest_local", "world", "fps", "frame_start",
    "feet", "leg_side", "leg_segment", "contact", "body_length",
)


def pose_cache_arrays(rig: Rig, pose: Pose) -> dict[str, np.ndarray]:
    """The cache's arrays for ``rig`` posed by ``pose``."""
    return {
        "joint_names": np.array(rig.names),
        "parents": rig.parents.astype(np.int64),
        "rest_local": rig.rest_local,
        "world": pose.world,
        "fps": np.float64(pose.fps),
        "frame_start": np.int64(pose.frame_start),
        "feet": rig.feet.astype(np.int64),
        "leg_side": rig.leg_side.astype(np.int64),
        "leg_segment": rig.leg_segment.astype(np.int64),
        "contact": pose.contact.astype(bool),
        "body_length": np.float64(rig.body_length),
    }


def write_pose_cache(path: str | os.PathLike, rig: Rig, pose: Pose) -> Path:
    """Write the cache atomically (temporary name, then rename). Returns the path."""
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, **pose_cache_arrays(rig, pose))
    return path


def read_pose_cache(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a cache back as a dict of arrays (no pickles).

    Raises
    ------
    PoseCacheError
        If the file is not an ``.npz`` archive, is truncated or corrupt, lacks
        one of :data:`POSE_CACHE_KEYS` or holds arrays of shapes that do not fit together.
    OSError
        If it cannot be read at all (missing, permission denied).
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise PoseCacheError(f"{path}: not a pose cache (a single array, not an .npz archive)")
            cache = {k: data[k] for k in data.files}
    except (ValueError, EOFError, zipfile.BadZipFile, zlib.error, KeyError, RuntimeError) as err:
        if isinstance(err, PoseCacheError):
            raise
        why = " ".join(str(err).split())[:120] or type(err).__name__
        raise PoseCacheError(f"{path}: not a readable pose cache (truncated or corrupt: {why})") from None
    except AttributeError:  # np.load of a plain .npy gives an array, which is no context manager
        raise PoseCacheError(f"{path}: not a pose cache (a single array, not an .npz archive)") from None
    _check_arrays(path, cache)
    return cache


def _check_arrays(path, cache: dict[str, np.ndarray]) -> None:
    """Refuse a cache without every key, or whose joint, frame and leg counts disagree."""
    missing = [k for k in POSE_CACHE_KEYS if k not in cache]
    if missing:
        raise PoseCacheError(f"{path}: not a pose cache of this version (no {', '.join(missing)})")
    world, feet, contact = cache["world"], cache["feet"], cache["contact"]
    joints = len(cache["joint_names"]) if cache["joint_names"].ndim == 1 else -1
    if (world.ndim != 4 or world.shape[1:] != (joints, 4, 4) or cache["parents"].shape != (joints,)
            or feet.ndim != 1 or contact.shape != (world.shape[0], len(feet))
            or any(cache[k].shape != feet.shape for k in ("leg_side", "leg_segment"))
            or any(cache[k].ndim != 0 for k in ("fps", "frame_start", "body_length"))):
        raise PoseCacheError(f"{path}: arrays of a pose cache whose shapes do not fit together "
                             f"(world {world.shape}, {joints} joint names, contact {contact.shape}, {feet.shape} feet)")
