"""The footage side of a comparison: silhouettes, leg tracks, scale and gait, checked for use.

:func:`measure_reference` turns what the user gave (video, ``--mask``,
``--tracks``, scale and view options, the settings file) into silhouettes and
the footage's gait, refusing footage that cannot be used with one line each:
tracks for legs the creature does not have, too few frames for one step
cycle, a moving camera (:mod:`render.compare.footage`; from the tracks:
planted tips drift, :func:`render.compare.footage_gait.stance_drift`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from render.compare.bodyparts import LegTracks, check_legs_exist, map_parts
from render.compare.footage import FootageError, footage_frame_rate, read_masks
from render.compare.footage_gait import FootageGait, measure_footage, stance_drift
from render.compare.scale import Scale, View, ground_from_image, head_tail_length_px, image_scale
from render.compare.settings import CompareSettings, load_settings
from render.compare.silhouettes import auto_masks, body_length_px
from render.compare.tracks import TrackError, read_tracks

__all__ = ["MAX_STANCE_DRIFT", "Reference", "ScaleOptions", "footage_frame_rate", "measure_footage_gait",
           "measure_reference"]

MAX_STANCE_DRIFT = 0.3
"""Planted tips drifting faster than this share of the tips' mean speed: the camera moves."""


@dataclass(frozen=True)
class ScaleOptions:
    """``--px-per-metre``, ``--body-length-m``, ``--scale-bar`` and ``--view``."""

    px_per_metre: float | None = None
    body_length_m: float | None = None
    scale_bar: tuple | None = None
    view: View = View.TOP


@dataclass(frozen=True)
class Reference:
    """What the footage shows.

    Attributes
    ----------
    masks : array of bool, shape (N, H, W), or None
    legs : LegTracks or None
    scale : Scale or None; None where no scale was given (strides and speeds then unknown)
    gait : FootageGait or None; with tracks
    body_px : float; the body's length in footage pixels (NaN if unknown)
    """

    masks: np.ndarray | None
    legs: LegTracks | None
    scale: Scale | None
    gait: FootageGait | None
    body_px: float


def _masks(mask: str | None, video: np.ndarray, settings: CompareSettings) -> np.ndarray | None:
    if mask is None:
        return None
    masks = auto_masks(video, settings.silhouettes.params()) if mask == "auto" else read_masks(mask)
    if masks.shape[1:] != video.shape[1:3]:
        raise FootageError(f"--mask: masks are {masks.shape[2]}x{masks.shape[1]}, "
                           f"the footage {video.shape[2]}x{video.shape[1]}")
    return masks


def measure_reference(video: np.ndarray | None, fps: float, mask: str | None, tracks_path: str | None,
                      scale_options: ScaleOptions, settings: CompareSettings,
                      creatures: list[tuple[str, np.ndarray]]) -> Reference:
    """Silhouettes and gait of the footage.

    Parameters
    ----------
    video : array of uint8, shape (N, H, W, 3); may be None without ``mask``
    fps : float; the footage's frame rate
    mask : ``"auto"``, a folder of PNG masks, or None
    tracks_path : str or None
    scale_options : ScaleOptions
    settings : CompareSettings
    creatures : list of (whose, leg_side (L,)); creatures whose legs the tracks must exist on

    Raises
    ------
    FootageError, TrackError, ScaleError
    """
    masks = _masks(mask, video, settings)
    legs = None
    if tracks_path is not None:
        tracks = read_tracks(tracks_path, settings.tracks.track).confident(settings.tracks.likelihood)
        legs = map_parts(tracks, settings.tracks.part_map())
        for whose, leg_side in creatures:
            check_legs_exist(legs, leg_side, tracks_path, whose)
    body_px, body_how = head_tail_length_px(*(legs.head, legs.tail) if legs else (None, None)), "head to tail tracks"
    if not body_px > 0 and masks is not None:
        body_px, body_how = float(np.median([body_length_px(m) for m in masks])), "silhouettes"
    scale = image_scale(scale_options.px_per_metre, scale_options.body_length_m, scale_options.scale_bar,
                        (body_px, body_how) if body_px > 0 else None)
    gait = None
    if legs is not None:
        body_m = scale_options.body_length_m or (body_px / scale.px_per_metre if scale and body_px > 0 else math.nan)
        gait = _footage_gait(legs, tracks_path, fps, scale, scale_options.view, body_m, settings)
    return Reference(masks, legs, scale, gait, body_px if body_px > 0 else math.nan)


def measure_footage_gait(footage: str, tracks: str, scale_options: ScaleOptions, settings: str | None,
                         leg_side: np.ndarray) -> Reference:
    """The gait of footage from its leg tracks alone (no silhouettes, no frame decoded): what ``render-review`` shows.

    Parameters
    ----------
    footage : path of the video (its frame rate times the tracks)
    tracks : path of the leg tracks
    scale_options : ScaleOptions
    settings : path of a compare settings YAML, or None
    leg_side : array of int, shape (L,); the render's creature's legs (the tracks' legs must exist on it)

    Raises
    ------
    FootageError, TrackError, ScaleError, SettingsError
        As ``render-compare`` does, one line each.
    """
    return measure_reference(None, footage_frame_rate(footage), None, tracks, scale_options, load_settings(settings),
                             [("the render's creature", np.asarray(leg_side))])


def _footage_gait(legs: LegTracks, path: str, fps: float, scale: Scale | None, view: View, body_m: float,
                  settings: CompareSettings) -> FootageGait:
    metric = scale or Scale(1.0, "none")  # without a scale, ground is in pixels: ratios hold, lengths do not
    ground = ground_from_image(legs.xy, metric, view)
    head = ground_from_image(legs.head, metric, view) if legs.head is not None else None
    gait = measure_footage(ground, legs.side, legs.number, fps, body_m, head, settings.contacts.params())
    if scale is None:
        s = gait.summary
        gait = FootageGait(gait.contact, gait.ground, gait.leg_side, gait.leg_segment, gait.fps, gait.table,
                           type(s)(**{**s.__dict__, "stride_m": math.nan, "stride_bl": math.nan,
                                      "speed_m_s": math.nan, "speed_bl_s": math.nan}), None)
    drift = stance_drift(gait.contact, gait.ground, fps)
    if drift > MAX_STANCE_DRIFT:
        raise FootageError(f"--tracks: {path}: moving camera detected: planted leg tips drift at {drift:.2f} of the "
                           f"tips' mean speed (at most {MAX_STANCE_DRIFT} with a fixed camera)")
    if gait.summary.steps == 0:
        raise TrackError(f"--tracks: {path}: too few frames for one step cycle: no leg touches down twice in "
                         f"{len(gait.contact)} frames")
    return gait
