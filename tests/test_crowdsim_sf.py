"""CrowdSim's circular social force robot against values computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crowdbench.registry import make_planner
from crowdbench_planners.crowdsim_sf import CrowdSimSF


def obs(velocity, goal, neighbors=(), v_max=1.0):
    """One agent at the origin (radius 0.3 m) with neighbours ``(x, y, radius)`` relative."""
    k = max(len(neighbors), 1)
    pos = np.zeros((1, k, 2), np.float32)
    rad = np.zeros((1, k), np.float32)
    mask = np.zeros((1, k), np.float32)
    for j, (x, y, r) in enumerate(neighbors):
        pos[0, j], rad[0, j], mask[0, j] = (x, y), r, 1.0
    return {
        "position": np.zeros((1, 2), np.float32),
        "velocity": np.array([velocity], np.float32),
        "goal": np.array([goal], np.float32),
        "v_max": np.array([[v_max]], np.float32),
        "radius": np.array([[0.3]], np.float32),
        "neighbor_position": pos,
        "neighbor_velocity": np.zeros_like(pos),
        "neighbor_radius": rad,
        "neighbor_mask": mask,
    }


def planner(**params) -> CrowdSimSF:
    sf = CrowdSimSF(**params)
    sf.reset(1, 0.25)
    return sf


def test_goal_pull_alone():
    # dv = KI (v_des - v) dt = 1 * (1 - 0) * 0.25 along +x
    out = planner().act(obs((0.0, 0.0), (3.0, 0.0)))
    np.testing.assert_allclose(out, [[0.25, 0.0]], atol=1e-7)


def test_one_neighbour_pushes_along_the_line_between_centres():
    # neighbour 1 m ahead (+x), both radii 0.3: push A exp((0.6 - 1) / B) = 2 e^-0.4 toward -x
    out = planner().act(obs((0.0, 0.0), (3.0, 0.0), [(1.0, 0.0, 0.3)]))
    want = (1.0 - 2.0 * math.exp(-0.4)) * 0.25
    np.testing.assert_allclose(out, [[want, 0.0]], atol=1e-6)
    # padding rows push nothing
    padded = obs((0.0, 0.0), (3.0, 0.0), [(1.0, 0.0, 0.3), (0.5, 0.5, 0.3)])
    padded["neighbor_mask"][0, 1] = 0.0
    np.testing.assert_allclose(planner().act(padded), out, atol=1e-7)


def test_new_velocity_is_scaled_down_to_v_pref():
    # moving at 1 m/s toward +x with a neighbour just behind: v + dv exceeds 1 m/s
    out = planner().act(obs((1.0, 0.0), (0.0, 5.0), [(-0.7, 0.0, 0.3)]))
    dv_x = ((0.0 - 1.0) + 2.0 * math.exp((0.6 - 0.7) / 1.0)) * 0.25
    dv_y = (1.0 - 0.0) * 0.25
    new = np.array([1.0 + dv_x, dv_y])
    assert np.hypot(*new) > 1.0
    np.testing.assert_allclose(out[0], new / np.hypot(*new), atol=1e-6)


def test_registered_with_crowdnavs_parameters():
    sf = make_planner("crowdsim_sf")
    assert (sf.params.A, sf.params.B, sf.params.KI) == (2.0, 1.0, 1.0)
    assert sf.sensing().max_obstacles == 0
    with pytest.raises(ValueError, match="B"):
        CrowdSimSF(B=0.0)
