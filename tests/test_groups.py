"""Planner groups: a stateless planner's neighbouring groups driven by one call, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from crowdbench.groups import Group, fused
from crowdbench.planner import Planner
from crowdbench.registry import available, make_planner, resolve
from crowdbench.scenario import resolve_scenario
from crowdbench.sim import CrowdSim

STATELESS = sorted(name for name in available() if resolve(name).stateless)


def test_the_shipped_model_based_planners_say_they_are_stateless():
    assert {"orca", "orca_full", "sfm", "linear"} <= set(STATELESS)
    assert not resolve("intention_gru").stateless  # a GRU keeps state by row


@pytest.mark.parametrize("name", STATELESS)
def test_a_stateless_planner_gives_each_row_what_it_gives_it_alone(name):
    """The contract ``stateless`` declares: rows are independent whatever N and reset say."""
    sim = CrowdSim(resolve_scenario("obstacle_field"), robot_planner=make_planner("orca"))
    planner = make_planner(name)
    for k in range(3):
        sim.reset(4, k)
        for _ in range(12):  # a crowd in motion, near walls
            sim.step(sim.planned(sim.observations()))
        obs = sim.observations()
        planner.reset(1, sim.dt)  # told one row, given all of them
        whole = np.asarray(planner.act(obs))
        parts = [
            np.asarray(planner.act({key: v[a:b] for key, v in obs.items()}))
            for a, b in ((0, 1), (1, 7), (7, len(whole)))
        ]
        assert whole.tobytes() == np.concatenate(parts).tobytes()


def _group(key: str, planner: Planner | None, rows: range, k: int = 20, m: int = 16) -> Group:
    return Group(key, planner, np.array(rows), np.full(len(rows), 5.0, np.float32), k, m)


def test_only_neighbouring_groups_of_one_stateless_planner_are_joined():
    orca, orca2, slow = (
        make_planner("orca"),
        make_planner("orca"),
        make_planner("orca", time_horizon=2.0),
    )
    joined = fused([_group("robot", orca, range(0, 1)), _group("crowd", orca2, range(1, 5))])
    assert [(g.key, g.rows.tolist(), g.planner) for g in joined] == [
        ("robot+crowd", [0, 1, 2, 3, 4], orca)
    ]
    kept = [
        [_group("a", orca, range(0, 1)), _group("b", slow, range(1, 5))],  # other params
        [_group("a", orca, range(0, 1)), _group("b", make_planner("sfm"), range(1, 5))],
        [_group("a", orca, range(0, 1)), _group("b", orca2, range(2, 5))],  # a gap between
        [_group("a", orca, range(0, 1)), _group("b", orca2, range(1, 5), k=10)],  # other K
        [_group("a", orca, range(0, 1)), _group("b", None, range(1, 5))],  # the user's agents
        [_group("a", make_planner("intention_gru"), range(0, 1)),
         _group("b", make_planner("intention_gru"), range(1, 2))],  # stateful
    ]  # fmt: skip
    for groups in kept:
        assert [g.key for g in fused(groups)] == [g.key for g in groups]


def test_a_joined_call_names_both_groups_when_it_fails():
    from crowdbench.groups import PlannerError

    sim = CrowdSim(resolve_scenario("high_density"), robot_planner=make_planner("orca"))
    sim.reset(0, 0)
    ((planner, group, _, _),) = sim.scene.driven  # the robot's and the crowd's ORCA: one call
    assert group.key == "robot:under_test+human:orca()" and len(group.rows) == sim.n_agents
    obs = sim.observations()
    obs["goal"][3] = np.nan
    with pytest.raises(PlannerError, match=r"robot:under_test\+human:orca\(\) returned non-finite"):
        sim.planned(obs)
