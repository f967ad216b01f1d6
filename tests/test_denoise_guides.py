"""The denoiser's guides: jittered like the beauty, they resolve what it resolves, and denoise it better.

The AOV pass's regular 2x2 strata (the frame's ``N`` and ``albedo``) alias the
ground's sub-pixel grid lines; OIDN, told its guides are clean, drew those
aliased lines into the picture. The beauty divided by its own samples' albedo
loses the texture's sampling noise, and the guide pass's sunlight shows OIDN
the legs' shadows. The tests use ``scenes/centipede_strike.yaml``, a shot no
setting was tuned on, at 96x54 (its grid lines are sub-pixel there).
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
from render.frames.denoise import EPS, Denoiser, shading_guide  # noqa: E402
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


@pytest.fixture(scope="module")
def reference(frame) -> np.ndarray:
    """The frame's beauty at ``CONVERGED_SPP`` (passes of 64), RGB float64, (H, W, 3)."""
    passes = CONVERGED_SPP // 64
    return sum(frame.render_beauty(seed=1000 + k, spp=64)[0][..., :3].astype(np.float64) for k in range(passes)) / passes


def test_the_guides_resolve_the_albedo_that_the_aov_pass_aliases(frame):
    _, converged, _, _ = frame.render_guides(seed=99, spp=CONVERGED_SPP)
    _, guide, _, _ = frame.render_guides(seed=1, spp=16)
    _, strata, _ = frame.render_aux(seed=1)
    # the same picture: equal means; but the guides' error is well under the regular strata's
    np.testing.assert_allclose(guide.mean(), strata.mean(), rtol=0.01)
    assert _rmse(guide, converged) < 0.6 * _rmse(strata, converged)


def test_the_guide_pass_denoises_better_than_the_aov_pass(frame, reference):
    denoise = Denoiser()
    with_guides, with_strata = [], []
    for seed in (1, 2):
        rgb = frame.render_beauty(seed=seed, spp=16)[0][..., :3]
        normal, albedo, _, _ = frame.render_guides(seed=seed, spp=GUIDE_SPP)
        with_guides.append(_rmse(denoise(rgb, albedo, normal), reference))
        normal, albedo, _ = frame.render_aux(seed=seed)
        with_strata.append(_rmse(denoise(rgb, albedo, normal), reference))
    assert denoise.failure is None
    assert sum(with_guides) < 0.95 * sum(with_strata)


def _open_ground(frame) -> np.ndarray:
    """(H, W) bool: pixels more than 3 px from any pixel whose centre sees the creature."""
    from scipy import ndimage

    _, part_id, _, _ = frame.render_ids(seed=1)
    return ~ndimage.binary_dilation(part_id > 0, iterations=3)


def test_the_beauty_with_its_aovs_is_the_beauty_as_rendered_and_at_equal_spp_they_are_the_guides(frame):
    rgba, _ = frame.render_beauty(seed=3, spp=16)
    same, normal, albedo, _ = frame.render_beauty_aov(seed=3, spp=16)
    np.testing.assert_array_equal(same, rgba)
    # with as many samples and one seed, the beauty's own AOV pass is the guide pass (both multijitter):
    # render.frames.passes.denoisable_beauty renders it once
    guide_normal, guide_albedo, _, _ = frame.render_guides(seed=3, spp=16)
    np.testing.assert_array_equal(albedo, guide_albedo)
    np.testing.assert_array_equal(normal, guide_normal)
    _, converged, _, _ = frame.render_guides(seed=99, spp=CONVERGED_SPP)
    np.testing.assert_allclose(albedo.mean(axis=(0, 1)), converged.mean(axis=(0, 1)), rtol=0.02)


def test_demodulating_by_the_samples_own_albedo_cancels_the_textures_sampling_noise(frame):
    """On open ground the beauty is the grid texture times a smooth light: two seeds' beauties differ along the
    sub-pixel grid lines, the beauties divided by their own samples' albedo hardly at all."""
    ground = _open_ground(frame)
    (a, _, albedo_a, _), (b, _, albedo_b, _) = (frame.render_beauty_aov(seed=s, spp=16) for s in (1, 2))
    a, b = a[..., :3][ground], b[..., :3][ground]
    shade_a, shade_b = a / (albedo_a[ground] + EPS), b / (albedo_b[ground] + EPS)

    def relative_noise(x, y):
        return _rmse(x, y) / float(np.mean(x))

    assert relative_noise(shade_a, shade_b) < 0.5 * relative_noise(a, b)


def test_the_shading_guide_shows_the_shadows_and_the_open_sky():
    sun = np.zeros((2, 3, 3), np.float32)
    sun[0] = 0.8  # lit row; the second row is in shadow
    albedo = np.full((2, 3, 3), 0.4, np.float32)
    sky = np.array([0.1, 0.1, 0.1], np.float32)
    guide = shading_guide(sun, albedo, sky)
    assert guide.min() >= 0 and guide.max() <= 1
    lit, shadow = 0.8 / (0.4 + EPS) + 0.1, 0.1
    np.testing.assert_allclose(guide[1] / guide[0], shadow / lit, rtol=1e-5)
    np.testing.assert_allclose(guide[0], 1.0, rtol=1e-5)  # scaled by its 99th percentile


def test_demodulated_and_shading_guided_denoising_beats_denoising_the_beauty(frame, reference):
    """On ``centipede_strike`` (not tuned on): at 16 spp, RMSE against 256 spp, two seeds."""
    denoise = Denoiser()
    demodulated, plain = [], []
    for seed in (1, 2):
        rgba, _, own_albedo, _ = frame.render_beauty_aov(seed=seed, spp=16)
        normal, albedo, sun, _ = frame.render_guides(seed=seed)
        shading = shading_guide(sun, albedo, frame.sky_radiance)
        demodulated.append(_rmse(denoise(rgba[..., :3], albedo, normal, own_albedo, shading), reference))
        plain.append(_rmse(denoise(rgba[..., :3], albedo, normal), reference))
    assert denoise.failure is None
    assert sum(demodulated) < 0.95 * sum(plain)  # 0.92 here; 0.72-0.84 at 320x180 on five shots


def test_demodulating_keeps_what_has_no_albedo_and_a_flat_textured_ground():
    """Left: ground of albedo 0.5 lit to 0.4; right: sky (albedo 0) of 0.8. Noise-free, so OIDN must give it back."""
    rgb = np.zeros((32, 48, 3), np.float32)
    albedo = np.zeros_like(rgb)
    rgb[:, :24], albedo[:, :24] = 0.4, 0.5
    rgb[:, 24:] = 0.8
    normal = np.zeros_like(rgb)
    normal[:, :24, 1] = 1.0
    sun = np.where(albedo > 0, 0.3, 0.8).astype(np.float32)
    out = Denoiser()(rgb, albedo, normal, albedo, shading_guide(sun, albedo, np.full(3, 0.1, np.float32)))
    np.testing.assert_allclose(out[:, :20], 0.4, rtol=0.02)
    np.testing.assert_allclose(out[:, 28:], 0.8, rtol=0.02)
