"""Metrics of docs/definitions.md §3 against values computed by hand."""

import dataclasses
import json
import math

import numpy as np
import pytest

from crowdbench.config import ConfigError
from crowdbench.metrics import (
    MERGE_DISTANCE,
    TAU_K,
    EpisodeRecord,
    compute_metrics,
    curvature,
    curvature_changes,
    curvature_discontinuity_ratio,
    merge_close_points,
)

INF = math.inf
S = 0.25  # one step at 1 m/s and dt = 0.25 s

# Along x for three steps, a 90-degree corner at (0.75, 0), along y for three steps.
CORNER = [(0, 0), (S, 0), (2 * S, 0), (3 * S, 0), (3 * S, S), (3 * S, 2 * S), (3 * S, 3 * S)]


def straight(n, step=S):
    return [(i * step, 0.0) for i in range(n)]


def record(outcome, distances, positions=None, time=10.0, optimal_time=8.0):
    if positions is None:
        positions = straight(len(distances) + 1)
    return EpisodeRecord(
        positions=np.array(positions, dtype=float),
        distances=np.array(distances, dtype=float),
        outcome=outcome,
        time=time,
        optimal_time=optimal_time,
    )


def test_tau_k_default_is_ln2():
    assert TAU_K == math.log(2)
    assert MERGE_DISTANCE == 1e-3


def test_straight_line_has_zero_curvature_and_ratio():
    pts = straight(10)
    assert np.array_equal(curvature(pts), np.zeros(8))  # 10 points -> 8 triples
    assert np.array_equal(curvature_changes(pts), np.zeros(7))  # -> 7 windows
    assert curvature_discontinuity_ratio(pts) == 0.0


def test_single_right_angle_turn():
    # Triple at the corner (0.5,0), (0.75,0), (0.75,0.25):
    #   cross = (0.75-0.5)(0.25-0) - (0-0)(0.75-0.5) = 0.0625
    #   d01 = 0.25, d12 = 0.25, d02 = 0.25 sqrt(2)
    #   k = 2 * 0.0625 / (0.25 * 0.25 * 0.25 sqrt(2)) = 8 / sqrt(2) = 4 sqrt(2) ~ 5.657 1/m
    # Every other triple is collinear: k = [0, 0, 4 sqrt(2), 0, 0]
    k_corner = 4 * math.sqrt(2)
    np.testing.assert_allclose(curvature(CORNER), [0, 0, k_corner, 0, 0], atol=1e-12)
    # dk = [0, 4 sqrt(2), 4 sqrt(2), 0]; 4 sqrt(2) >= ln 2, so 2 of 4 windows: ratio 0.5
    np.testing.assert_allclose(curvature_changes(CORNER), [0, k_corner, k_corner, 0], atol=1e-12)
    assert curvature_discontinuity_ratio(CORNER) == 0.5


def test_corner_with_unit_spacing_scales_curvature():
    # Same corner at 1 m spacing: k = 2 * 1 / (1 * 1 * sqrt(2)) = sqrt(2) ~ 1.414 >= ln 2
    pts = [(x * 4, y * 4) for x, y in CORNER]
    np.testing.assert_allclose(curvature(pts), [0, 0, math.sqrt(2), 0, 0], atol=1e-12)
    assert curvature_discontinuity_ratio(pts) == 0.5
    # With tau_k = 1.5 > sqrt(2) no window is discontinuous
    assert curvature_discontinuity_ratio(pts, tau_k=1.5) == 0.0


def test_threshold_is_inclusive():
    # U-turn onto the start (see test_u_turn_onto_itself): dk = |0 - 2| = 2 exactly
    pts = [(0, 0), (1, 0), (0, 0), (-1, 0)]
    assert curvature_discontinuity_ratio(pts, tau_k=2.0) == 1.0
    assert curvature_discontinuity_ratio(pts, tau_k=2.0 + 1e-9) == 0.0


def test_stationary_robot_has_no_window():
    pts = [(1.0, 2.0)] * 10
    assert len(merge_close_points(pts)) == 1
    assert curvature(pts).shape == (0,)
    assert curvature_changes(pts).shape == (0,)
    assert math.isnan(curvature_discontinuity_ratio(pts))


def test_fewer_than_four_points_has_no_window():
    assert math.isnan(curvature_discontinuity_ratio(straight(3)))
    assert math.isnan(curvature_discontinuity_ratio(np.zeros((0, 2))))
    assert curvature_changes(straight(3)).shape == (0,)
    assert curvature(straight(3)).shape == (1,)


def test_merge_close_points():
    # 0.5 mm from the previous kept point: merged into it
    merged = merge_close_points([(0, 0), (0.0005, 0), (1, 0)])
    np.testing.assert_array_equal(merged, [(0, 0), (1, 0)])
    # Creeping 0.4 mm a step: distances to the last kept point (0,0) are 0.4, 0.8, 1.2 mm,
    # so the third move is kept although every raw step is below 1 mm
    creeping = [(0, 0), (0.0004, 0), (0.0008, 0), (0.0012, 0)]
    np.testing.assert_array_equal(merge_close_points(creeping), [(0, 0), (0.0012, 0)])
    # Exactly 1 mm apart: "closer than" is strict, both kept
    np.testing.assert_array_equal(merge_close_points([(0, 0), (0.001, 0)]), [(0, 0), (0.001, 0)])
    # The input is not modified
    pts = np.array([(0.0, 0.0), (0.0, 0.0)])
    merge_close_points(pts)
    assert pts.shape == (2, 2)


def test_stop_in_the_corner_still_counts_the_turn():
    # The robot waits at the corner for 4 steps, jittering by 0.1 mm; after merging the
    # path is CORNER again, so k and dk are those of test_single_right_angle_turn
    corner = CORNER[3]
    wait = [corner, (corner[0] + 1e-4, corner[1]), corner, (corner[0], corner[1] + 1e-4)]
    pts = CORNER[:3] + wait + CORNER[4:]
    np.testing.assert_allclose(merge_close_points(pts), CORNER)
    np.testing.assert_allclose(curvature(pts), curvature(CORNER))
    assert curvature_discontinuity_ratio(pts) == 0.5


def test_regular_zig_zag_has_constant_unsigned_curvature():
    # Every triple, e.g. (0,0), (1,1), (2,0): |cross| = |1*0 - 1*2| = 2,
    # d01 = d12 = sqrt(2), d02 = 2 -> k = 2*2 / (sqrt(2) sqrt(2) 2) = 1.
    # Curvature is unsigned, so left and right turns alike: dk = 0, ratio 0
    pts = [(0, 0), (1, 1), (2, 0), (3, 1), (4, 0), (5, 1)]
    np.testing.assert_allclose(curvature(pts), [1, 1, 1, 1])
    np.testing.assert_allclose(curvature_changes(pts), [0, 0, 0], atol=1e-12)
    assert curvature_discontinuity_ratio(pts) == 0.0


def test_zig_zag_of_two_scales():
    pts = [(0, 0), (1, 1), (2, 0), (2.25, 0.25), (2.5, 0)]
    # k0: (0,0), (1,1), (2,0) as above: 1
    # k1: (1,1), (2,0), (2.25,0.25): cross = 1*(-0.75) - (-1)*1.25 = 0.5,
    #     d01 = sqrt(2), d12 = sqrt(1/8), d02 = sqrt(17/8), product = sqrt(34)/8
    #     -> k1 = 2*0.5 / (sqrt(34)/8) = 8/sqrt(34) ~ 1.372
    # k2: (2,0), (2.25,0.25), (2.5,0): |cross| = |0.25*0 - 0.25*0.5| = 0.125,
    #     d01 = d12 = sqrt(1/8), d02 = 0.5 -> k2 = 0.25 / (1/8 * 0.5) = 4
    k1 = 8 / math.sqrt(34)
    np.testing.assert_allclose(curvature(pts), [1, k1, 4])
    # dk = [k1 - 1 ~ 0.372 < ln 2, 4 - k1 ~ 2.628 >= ln 2] -> ratio 1/2
    np.testing.assert_allclose(curvature_changes(pts), [k1 - 1, 4 - k1])
    assert curvature_discontinuity_ratio(pts) == 0.5


@pytest.mark.parametrize("radius", [0.5, 2.0, 10.0])
def test_circle_arc_has_curvature_one_over_radius(radius):
    # Any three points of a circle have that circle as circumscribed circle: k = 1/R
    theta = np.linspace(0.0, 3.0, 25)
    pts = np.stack([radius * np.cos(theta), radius * np.sin(theta)], axis=1)
    np.testing.assert_allclose(curvature(pts), np.full(23, 1 / radius), rtol=1e-9)
    np.testing.assert_allclose(curvature_changes(pts), np.zeros(22), atol=1e-9)
    assert curvature_discontinuity_ratio(pts) == 0.0


def test_u_turn_onto_itself():
    # (0,0) -> (1,0) -> (0,0): d02 = 0, the smallest circle through both points has
    # diameter d01 = 1: k0 = 2 / 1 = 2. Then (1,0), (0,0), (-1,0) is collinear: k1 = 0
    pts = [(0, 0), (1, 0), (0, 0), (-1, 0)]
    np.testing.assert_allclose(curvature(pts), [2, 0])
    assert curvature_discontinuity_ratio(pts) == 1.0
    # Returning to within the merge distance of the start counts as the same reversal:
    # k0 = 4 / (d01 + d12) = 4 / (1 + 0.9995)
    near = [(0, 0), (1, 0), (0.0005, 0), (-1, 0)]
    np.testing.assert_allclose(curvature(near)[0], 4 / (1 + 0.9995))


def test_collinear_reversal_short_of_start_has_zero_curvature():
    # (0,0) -> (2,0) -> (1,0): cross = 0 and d02 = 1 > 0, so k = 0 (docs/definitions.md's formula)
    np.testing.assert_array_equal(curvature([(0, 0), (2, 0), (1, 0)]), [0.0])


def test_curvature_rejects_bad_points():
    with pytest.raises(ValueError, match="shape"):
        curvature(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="finite"):
        curvature([(0, 0), (math.nan, 1), (2, 2)])
    with pytest.raises(ValueError, match="merge_distance"):
        merge_close_points(straight(4), merge_distance=0.0)


def test_record_json_round_trip_keeps_inf():
    rec = record("success", [0.3, INF, -0.0], time=12.5, optimal_time=8.0)
    data = rec.to_dict()
    assert data["distances"] == [0.3, None, -0.0]
    text = json.dumps(data, allow_nan=False)  # standard JSON: no Infinity token
    back = EpisodeRecord.from_dict(json.loads(text))
    assert back == rec
    assert back.distances[1] == INF
    assert back.n_steps == 3


def test_record_is_frozen_and_read_only():
    rec = record("timeout", [1.0, 2.0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        rec.time = 3.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        rec.positions[0, 0] = 5.0
    source = np.zeros((2, 2))
    rec2 = EpisodeRecord(source, np.array([1.0]), "timeout", 1.0, 1.0)
    source[0, 0] = 7.0  # the record holds a copy
    assert rec2.positions[0, 0] == 0.0


def test_record_validation():
    with pytest.raises(ValueError, match="one per step"):
        record("success", [1.0, 1.0], positions=straight(2))
    with pytest.raises(ValueError, match="nan"):
        record("success", [math.nan])
    with pytest.raises(ValueError, match="nan"):
        record("success", [-INF])
    with pytest.raises(ValueError, match="outcome"):
        record("crash", [1.0])
    with pytest.raises(ValueError, match="time"):
        record("success", [1.0], time=-1.0)
    with pytest.raises(ValueError, match="positions"):
        record("success", [1.0, 1.0], positions=[(0, 0), (math.inf, 0), (1, 0)])
    # A planner error before the first step: one position, no distance
    rec = record("planner_error", [], positions=[(0, -4)])
    assert rec.n_steps == 0


def test_from_dict_errors_name_the_key():
    data = record("success", [1.0]).to_dict()
    with pytest.raises(ConfigError, match=r"ep\.json: colour: unknown key \(allowed: positions"):
        EpisodeRecord.from_dict({**data, "colour": 1}, source="ep.json")
    del data["time"]
    with pytest.raises(ConfigError, match="time: missing required key"):
        EpisodeRecord.from_dict(data)


def seed_of_four():
    # A: success, 4 steps, d = [1.0, 0.4, 0.0, inf], corner path (ratio 1, see below)
    # B: success, 3 steps, d = [0.5, 0.6, 0.49], straight (1 window, ratio 0)
    # C: collision, 2 steps, d = [0.2, -0.1], 3 points: no window
    # D: timeout, 3 steps, d = [inf, inf, inf], straight (1 window, ratio 0)
    corner = [(0, 0), (S, 0), (2 * S, 0), (2 * S, S), (2 * S, 2 * S)]
    return [
        record("success", [1.0, 0.4, 0.0, INF], positions=corner, time=10.0),
        record("success", [0.5, 0.6, 0.49], time=12.0),
        record("collision", [0.2, -0.1], time=3.0),
        record("timeout", [INF, INF, INF], time=50.0),
    ]


def test_compute_metrics_by_hand():
    m = compute_metrics(seed_of_four())
    assert set(m) == {
        "M_sr", "M_cr", "M_tr", "M_per", "M_at", "M_dr", "M_md", "M_cdr", "T_star",
        "n_episodes",
    }  # fmt: skip
    assert m["n_episodes"] == 4
    assert (m["M_sr"], m["M_cr"], m["M_tr"], m["M_per"]) == (0.5, 0.25, 0.25, 0.0)
    # successes A and B: (10 + 12) / 2
    assert m["M_at"] == 11.0
    assert m["T_star"] == 8.0
    # discomfort (0 <= d < 0.5): A 0.4 and 0.0 (lower boundary included) -> 2;
    # B 0.49 (0.5 is the excluded upper boundary) -> 1; C 0.2 (-0.1 is a collision) -> 1;
    # D inf -> 0. Steps: 4 + 3 + 2 + 3 = 12 -> 4 / 12
    assert m["M_dr"] == pytest.approx(1 / 3, abs=1e-15)
    # non-collision minima: A 0.0, B 0.49, D inf (never sensed a human: left out)
    assert m["M_md"] == pytest.approx((0.0 + 0.49) / 2, abs=1e-15)
    # A: k = [0, 4 sqrt(2), 0], dk = [4 sqrt(2), 4 sqrt(2)] -> 2/2 = 1; B, D: 0; C: none
    assert m["M_cdr"] == pytest.approx((1 + 0 + 0) / 3, abs=1e-15)


def test_discomfort_distance_parameter():
    # With 0.6 m, B's 0.5 also counts and B's 0.6 does not: 5 / 12
    m = compute_metrics(seed_of_four(), discomfort_distance=0.6)
    assert m["M_dr"] == pytest.approx(5 / 12, abs=1e-15)


def test_no_success():
    m = compute_metrics([record("timeout", [1.0, 1.0]), record("collision", [0.1, -0.2])])
    assert m["M_sr"] == 0.0
    assert math.isnan(m["M_at"])
    assert math.isnan(m["T_star"])
    assert m["M_md"] == 1.0  # only the timeout is a non-collision episode


def test_all_collisions():
    m = compute_metrics([record("collision", [0.3, -0.1]), record("collision", [-0.05])])
    assert m["M_cr"] == 1.0
    assert m["M_sr"] == 0.0
    assert math.isnan(m["M_md"])  # no non-collision episode
    # discomfort: 0.3 only; steps 2 + 1 -> 1/3
    assert m["M_dr"] == pytest.approx(1 / 3, abs=1e-15)


def test_no_human_ever_sensed():
    m = compute_metrics([record("success", [INF] * 4, time=9.0, optimal_time=8.0)])
    assert m["M_dr"] == 0.0
    assert math.isnan(m["M_md"])
    assert m["M_at"] == 9.0


def test_stationary_episode_is_excluded_from_cdr():
    still = record("timeout", [1.0] * 5, positions=[(0, -4)] * 6)
    turn = record("success", [1.0] * 6, positions=CORNER)
    m = compute_metrics([still, turn])
    assert m["M_cdr"] == 0.5  # the corner alone, see test_single_right_angle_turn
    assert math.isnan(compute_metrics([still])["M_cdr"])


def test_planner_errors_count_in_the_episodes():
    m = compute_metrics([record("success", [1.0] * 3), record("planner_error", [], [(0, 0)])])
    assert (m["M_sr"], m["M_per"]) == (0.5, 0.5)
    assert m["M_sr"] + m["M_cr"] + m["M_tr"] + m["M_per"] == 1.0
    only_errors = compute_metrics([record("planner_error", [], [(0, 0)])])
    assert math.isnan(only_errors["M_dr"])  # no step at all
    assert math.isnan(only_errors["M_md"])


def test_no_episodes_is_an_error():
    with pytest.raises(ValueError, match="no episodes"):
        compute_metrics([])
