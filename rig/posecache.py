"""The pose cache ``pose.npz`` (DESIGN.md): a walk anyone can check from one file.

Keys: ``joint_names`` (J,), ``parents`` (J,) int (-1 for root), ``rest_local``
(J,4,4), ``world`` (F,J,4,4), ``fps``, ``frame_start``, ``feet`` (L,) joint
index of each foot tip, ``leg_side`` (L,) (+1 left, -1 right),
``leg_segment`` (L,), ``contact`` (F,L) bool, ``body_length``.

The file is written as it is posed (:func:`write_pose_cache_chunks`): one
deflated zip member per array as ``np.savez_compressed`` makes them, the
``world`` member's ``.npy`` header written with the final shape first and
its rows streamed after it, chunk by chunk; ``contact`` (F, L) is small and
kept until the end. ``np.load`` reads the file as any ``.npz``.
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path
from typing import Iterable

import numpy as np
from numpy.lib import format as npy_format

from .atomic_files import atomic_path
from .skeleton import Pose, Rig

__all__ = ["POSE_CACHE_KEYS", "pose_cache_arrays", "pose_cache_bytes", "read_pose_cache", "write_pose_cache",
           "write_pose_cache_chunks"]

POSE_CACHE_KEYS = (
    "joint_names", "parents", "rest_local", "world", "fps", "frame_start",
    "feet", "leg_side", "leg_segment", "contact", "body_length",
)


def pose_cache_arrays(rig: Rig, pose: Pose) -> dict[str, np.ndarray]:
    """The cache's arrays for ``rig`` posed by ``pose``."""
    posed = {"world": pose.world, "fps": np.float64(pose.fps), "frame_start": np.int64(pose.frame_start),
             "contact": pose.contact.astype(bool)}
    return {name: posed.get(name, array) for name, array in _rig_arrays(rig).items()}


def _rig_arrays(rig: Rig) -> dict[str, np.ndarray | None]:
    """The cache's arrays of ``rig`` in :data:`POSE_CACHE_KEYS` order; the pose's entries None."""
    return {
        "joint_names": np.array(rig.names),
        "parents": rig.parents.astype(np.int64),
        "rest_local": rig.rest_local,
        "world": None,
        "fps": None,
        "frame_start": None,
        "feet": rig.feet.astype(np.int64),
        "leg_side": rig.leg_side.astype(np.int64),
        "leg_segment": rig.leg_segment.astype(np.int64),
        "contact": None,
        "body_length": np.float64(rig.body_length),
    }


def write_pose_cache(path: str | os.PathLike, rig: Rig, pose: Pose) -> Path:
    """Write the cache of a whole ``pose`` atomically (temporary name, then rename). Returns the path."""
    return write_pose_cache_chunks(path, rig, [pose], len(pose.world), pose.fps, pose.frame_start)


def pose_cache_bytes(n_frames: int, n_joints: int) -> int:
    """Upper bound of the cache's ``world`` in bytes before compression (float64 (F, J, 4, 4))."""
    return n_frames * n_joints * 16 * 8


def _write_member(archive: zipfile.ZipFile, name: str, array: np.ndarray) -> None:
    with archive.open(f"{name}.npy", "w", force_zip64=True) as f:
        npy_format.write_array(f, np.asanyarray(array), allow_pickle=False)


def write_pose_cache_chunks(path: str | os.PathLike, rig: Rig, chunks: Iterable[Pose], n_frames: int,
                            fps: float, frame_start: int) -> Path:
    """Write the cache atomically from ``chunks``, consecutive poses of ``n_frames`` frames in all.

    Only one chunk is held at a time. Returns the path.

    Raises
    ------
    ValueError
        If the chunks do not add up to ``n_frames`` frames starting at ``frame_start``.
    """
    path = Path(path)
    shape = (n_frames, rig.n_joints, 4, 4)
    contact = np.zeros((n_frames, len(rig.feet)), dtype=bool)
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED, allowZip64=True) as archive:
        done = 0
        with archive.open("world.npy", "w", force_zip64=True) as f:
            header = {"descr": npy_format.dtype_to_descr(np.dtype("<f8")), "fortran_order": False, "shape": shape}
            npy_format.write_array_header_1_0(f, header)
            for pose in chunks:
                if pose.frame_start != frame_start + done or done + len(pose.world) > n_frames:
                    raise ValueError(f"pose chunk from frame {pose.frame_start} does not follow frame "
                                     f"{frame_start + done - 1} of {n_frames} frames")
                f.write(np.ascontiguousarray(pose.world, dtype="<f8").tobytes())
                contact[done : done + len(pose.world)] = pose.contact
                done += len(pose.world)
        if done != n_frames:
            raise ValueError(f"pose chunks hold {done} frames, expected {n_frames}")
        posed = {"contact": contact, "fps": np.float64(fps), "frame_start": np.int64(frame_start)}
        for name, array in _rig_arrays(rig).items():
            if name != "world":
                _write_member(archive, name, posed.get(name, array))
    return path


def read_pose_cache(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a cache back as a dict of arrays (no pickles)."""
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}
