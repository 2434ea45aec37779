"""``preferred_velocity``'s compiled pass gives numpy's arithmetic bit for bit, in every dtype."""

from __future__ import annotations

import numpy as np
import pytest

from crowdbench.planner import preferred_velocity


def numpy_preferred(obs: dict[str, np.ndarray]) -> np.ndarray:
    """The vectorised expression the compiled pass replaced (float32 as RVO2 computes it)."""
    with np.errstate(invalid="ignore"):  # inf * 0 where a goal is not finite
        to_goal = (obs["goal"] - obs["position"]).astype(np.float32)
        speed = obs["v_max"][:, 0]
        dist = np.sqrt((to_goal * to_goal).sum(axis=1, dtype=np.float32))
        scale = np.ones_like(dist)
        far = dist > speed
        scale[far] = speed[far] / dist[far]
        return (to_goal * scale[:, None]).astype(np.float32)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("speed_dtype", [np.float32, np.float64])
def test_matches_the_vectorised_expression_bit_for_bit(dtype, speed_dtype):
    rng = np.random.default_rng(0)
    n = 4000
    obs = {
        "goal": rng.uniform(-8, 8, (n, 2)).astype(dtype),
        "position": rng.uniform(-8, 8, (n, 2)).astype(dtype),
        "v_max": rng.uniform(0.0, 2.0, (n, 1)).astype(speed_dtype),
    }
    # near the goal (within a second of travel), on it, and exactly one speed away
    obs["position"][:500] = obs["goal"][:500] + rng.normal(0, 0.3, (500, 2)).astype(dtype)
    obs["position"][500:510] = obs["goal"][500:510]
    obs["position"][510:520] = obs["goal"][510:520] - np.array([1.0, 0.0], dtype=dtype)
    obs["v_max"][510:520] = 1.0
    got = preferred_velocity(obs)
    assert got.dtype == np.float32 and got.shape == (n, 2)
    assert got.tobytes() == numpy_preferred(obs).tobytes()


def test_views_and_non_finite_values_as_numpy():
    rng = np.random.default_rng(1)
    block = rng.uniform(-5, 5, (30, 6)).astype(np.float32)
    obs = {"goal": block[:, 0:2], "position": block[:, 2:4], "v_max": block[:, 4:5] + 5}
    obs["position"][3] = np.nan
    obs["goal"][4] = np.inf
    want = numpy_preferred(obs)
    np.testing.assert_array_equal(preferred_velocity(obs), want)  # NaN where numpy has it


def test_on_the_goal_stands_still_and_near_it_arrives_in_a_second():
    obs = {
        "goal": np.array([[1.0, 1.0], [0.3, 0.4], [3.0, 4.0]], np.float32),
        "position": np.zeros((3, 2), np.float32),
        "v_max": np.ones((3, 1), np.float32),
    }
    obs["position"][0] = obs["goal"][0]
    v = preferred_velocity(obs)
    np.testing.assert_array_equal(v[0], [0.0, 0.0])
    np.testing.assert_allclose(v[1], [0.3, 0.4], rtol=1e-6)  # 0.5 m away: 0.5 m/s
    np.testing.assert_allclose(v[2], [0.6, 0.8], rtol=1e-6)  # 5 m away: v_max, toward it
