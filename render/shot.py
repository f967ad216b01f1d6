"""The whole shot: ``creature``, ``motion``, ``camera``, ``render``, ``output``.

``creature`` and ``motion`` are defined in ``rig.params`` (the rig is built
from them without any knowledge of files); the sections only the renderer
reads are defined here. Loading from YAML with readable errors is
``render.config``.
"""

from __future__ import annotations

from enum import Enum
from typing import Annotated, Literal, Optional

from pydantic import Field, model_validator

from rig.params import CreatureParams, MotionParams, Strict

__all__ = ["CameraMode", "CameraParams", "RenderParams", "OutputParams", "Shot"]


class CameraMode(str, Enum):
    TRACK = "track"
    FIXED = "fixed"
    TURNTABLE = "turntable"


Vec3 = tuple[float, float, float]


class CameraParams(Strict):
    mode: CameraMode = CameraMode.TRACK
    fov: Annotated[float, Field(gt=1, lt=170)] = 35.0


class RenderParams(Strict):
    resolution: tuple[Annotated[int, Field(ge=8, le=16384)], Annotated[int, Field(ge=8, le=16384)]] = (640, 360)
    spp: Annotated[int, Field(ge=1, le=65536)] = 64
    fps: Annotated[float, Field(gt=0, le=1000)] = 24.0
    frames: tuple[Annotated[int, Field(ge=1)], Annotated[int, Field(ge=1)]] = (1, 48)
    variant: str = "auto"

    @model_validator(mode="after")
    def _frames_ordered(self) -> "RenderParams":
        first, last = self.frames
        if last < first:
            raise ValueError(f"frames: last frame {last} is before first frame {first}")
        return self


class OutputParams(Strict):
    dir: str = "out/millipede"
    name: str = Field("millipede", pattern=r"^[A-Za-z0-9_.-]+$")


class Shot(Strict):
    creature: CreatureParams = CreatureParams()
    motion: MotionParams = MotionParams()
    camera: CameraParams = CameraParams()
    render: RenderParams = RenderParams()
    output: OutputParams = OutputParams()
