"""The denoiser's guides: jittered like the beauty, they resolve what it resolves, and denoise it better.

The AOV pass's regular 2x2 strata (the frame's ``N`` and ``albedo``) alias the
ground's sub-pixel grid lines; OIDN, told its guides are clean, drew those
aliased lines into the picture. Both tests use ``scenes/centipede_strike.yaml``,
a shot no setting was tuned on, at 96x54 (its grid lines are sub-pixel there).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mitsuba")
pytest.importorskip("pyoidn")

from render.backend.renderer import Renderer, choose_variant  # noqa: E402
from render.backend.scene import GUIDE_SPP, scene_dict  # noqa: E402
from render.config.loader import load_shot  # noqa: E402
from render.config.shot import Shot  # noqa: E402
from render.frames.denoise import Denoiser  # noqa: E402
from render.frames.passes import pose_creature  # noqa: E402
from render.frames.sequence import plan_shot  # noqa: E402

FRAME = 10
CONVERGED_SPP = 256


def _rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a, np.float64) - b) ** 2)))


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    """A renderer holding frame ``FRAME`` of ``centipede_strike`` at 96x54 (no motion blur)."""
    data = load_shot("scenes/centipede_strike.yaml").shot.model_dump(mode="json")
    data["render"] = {**data["render"], "resolution": [96, 54], "shutter": 0}
    data["output"] = {"dir": str(tmp_path_factory.mktemp("strike")), "name": "strike", "preview": False,
                      "pose_cache": False}
    plan = plan_shot(Shot.model_validate(data))
    choose_variant(plan.shot.render.variant)
    points = plan.pose.positions.reshape(-1, 3)
    renderer = Renderer(scene_dict(plan.shot, plan.mesh.parts, np.stack([points.min(0), points.max(0)])), spp=16)
    i = FRAME - plan.pose.frame_start
    pose_creature(renderer, plan.rig, plan.mesh, plan.pose.world[i])
    renderer.set_camera(plan.camera.origins[i], plan.camera.targets[i])
    return renderer


def test_the_guides_resolve_the_albedo_that_the_aov_pass_aliases(frame):
    _, converged, _ = frame.render_guides(seed=99, spp=CONVERGED_SPP)
    _, guide, _ = frame.render_guides(seed=1)
    _, strata, _ = frame.render_aux(seed=1)
    # the same picture: equal means; but the guides' error is well under the regular strata's
    np.testing.assert_allclose(guide.mean(), strata.mean(), rtol=0.01)
    assert _rmse(guide, converged) < 0.6 * _rmse(strata, converged)


def test_the_guide_pass_denoises_better_than_the_aov_pass(frame):
    reference = sum(frame.render_beauty(seed=1000 + k, spp=64)[0][..., :3].astype(np.float64)
                    for k in range(CONVERGED_SPP // 64)) / (CONVERGED_SPP // 64)
    denoise = Denoiser()
    with_guides, with_strata = [], []
    for seed in (1, 2):
        rgb = frame.render_beauty(seed=seed, spp=16)[0][..., :3]
        normal, albedo, _ = frame.render_guides(seed=seed, spp=GUIDE_SPP)
        with_guides.append(_rmse(denoise(rgb, albedo, normal), reference))
        normal, albedo, _ = frame.render_aux(seed=seed)
        with_strata.append(_rmse(denoise(rgb, albedo, normal), reference))
    assert denoise.failure is None
    assert sum(with_guides) < 0.95 * sum(with_strata)
