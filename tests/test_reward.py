"""reward_terms: the formulas of docs/definitions.md §5 as numpy writes them, world or batch."""

from __future__ import annotations

import numpy as np

from crowdbench.reward import curvature_change, reward_terms
from crowdbench.scenario import RewardSpec
from crowdbench.specs import PUBLISHED_REWARD


def numpy_terms(spec, d_min, collided, reached, dist_prev, dist_now, last4):
    """docs/definitions.md §5 in vectorised numpy (the formulas of reward.py's comments)."""
    event = np.where(collided, spec.collision, np.where(reached, spec.goal, 0.0))
    uncomfortable = (~collided) & (~reached) & (d_min >= 0) & (d_min < spec.discomfort_distance)
    discomfort = np.where(
        uncomfortable, spec.discomfort_offset + spec.discomfort_slope * d_min, 0.0
    )
    progress = spec.progress * (dist_prev - dist_now)
    curvature = np.zeros_like(progress)
    if spec.w_smooth > 0 and last4 is not None:
        p = 1.0 - np.exp(-curvature_change(last4))
        curvature = -spec.w_smooth * np.where(
            p > spec.curvature_threshold, spec.curvature_scale * p, 0.0
        )
    total = event + discomfort + progress + curvature
    terms = {"event": event, "discomfort": discomfort, "progress": progress,
             "curvature": curvature}  # fmt: skip
    if spec.time_cost:  # a probe's term, every step; absent at 0
        terms["time"] = np.full_like(progress, -spec.time_cost)
        total = total + terms["time"]
    return {**terms, "total": total}


def random_inputs(rng, n):
    d = rng.choice([-0.1, 0.0, 0.1, 0.2, 0.5, np.inf, np.nan], n) + rng.normal(0, 0.05, n)
    d[::5] = 0.2  # exactly the published discomfort distance
    d[1::5] = 0.25  # exactly the default (CrowdNav++'s)
    collided, reached = rng.random(n) < 0.2, rng.random(n) < 0.2
    dist_prev, dist_now = rng.uniform(0, 8, n), rng.uniform(0, 8, n)
    dist_now[::3] = dist_prev[::3]  # no progress
    last4 = np.cumsum(rng.normal(0, 0.3, (n, 4, 2)), axis=1)
    return d, collided, reached, dist_prev, dist_now, last4


def test_terms_match_the_numpy_formulas_bit_for_bit():
    rng = np.random.default_rng(0)
    specs = (
        RewardSpec(),
        PUBLISHED_REWARD,
        RewardSpec(w_smooth=0.2, progress=-0.5),
        RewardSpec(w_smooth=0.2, time_cost=0.1),
    )
    for spec in specs:
        args = random_inputs(rng, 200)
        got = reward_terms(spec, *args)
        want = numpy_terms(spec, *args)
        assert list(got) == list(want)
        for key in want:
            assert got[key].tobytes() == want[key].tobytes(), key


def test_a_time_cost_takes_the_same_from_every_step_and_is_absent_at_zero():
    rng = np.random.default_rng(2)
    args = random_inputs(rng, 50)
    without = reward_terms(RewardSpec(), *args)
    with_cost = reward_terms(RewardSpec(time_cost=0.05), *args)
    assert "time" not in without and set(with_cost) == {*without, "time"}
    assert np.array_equal(with_cost["time"], np.full(50, -0.05))
    finite = np.isfinite(without["total"])
    assert np.allclose(with_cost["total"][finite], without["total"][finite] - 0.05)


def test_a_batch_of_worlds_gives_each_world_its_terms():
    rng = np.random.default_rng(1)
    spec = RewardSpec(w_smooth=0.2)
    n_b, n_r = 5, 3
    d, collided, reached, prev, now, last4 = random_inputs(rng, n_b * n_r)
    got = reward_terms(
        spec,
        d.reshape(n_b, n_r),
        collided.reshape(n_b, n_r),
        reached.reshape(n_b, n_r),
        prev.reshape(n_b, n_r),
        now.reshape(n_b, n_r),
        last4.reshape(n_b, n_r, 4, 2),
    )
    for b in range(n_b):
        rows = slice(b * n_r, (b + 1) * n_r)
        want = reward_terms(spec, d[rows], collided[rows], reached[rows], prev[rows], now[rows],
                            last4[rows])  # fmt: skip
        for key, value in want.items():
            assert got[key].shape == (n_b, n_r)
            assert got[key][b].tobytes() == value.tobytes(), key
