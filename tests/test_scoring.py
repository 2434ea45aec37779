"""Scores of docs/definitions.md §4 against values computed by hand."""

import dataclasses
import math

import numpy as np
import pytest

from crowdbench.config import ConfigError, describe
from crowdbench.metrics import EpisodeRecord, compute_metrics
from crowdbench.scoring import (
    DEFAULT_WEIGHTS,
    ScoreParams,
    Summary,
    Weights,
    aggregate,
    rank,
    score,
    t_quantile_975,
)

NAN = math.nan


def metrics(**overrides):
    # A perfect seed; each test changes what it studies
    base = {"M_sr": 1.0, "M_cr": 0.0, "M_dr": 0.0, "M_md": 0.5, "M_cdr": 0.0, "M_at": 8.0}
    return {**base, **overrides}


def scores(tau_S=0.05, T_star=8.0, **kw):
    m = {k: kw.pop(k) for k in list(kw) if k.startswith("M_")}
    return score(metrics(**m), tau_S=tau_S, T_star=T_star, **kw)


@pytest.mark.parametrize(
    ("m_cr", "tau_s", "beta", "expected"),
    [
        (0.05, 0.05, 4.0, 0.5),  # (0.05/0.05)^4 = 1 -> 1/2
        (0.10, 0.05, 4.0, 1 / 17),  # 2^4 = 16 -> 1/17
        (0.05, 0.10, 4.0, 16 / 17),  # 0.5^4 = 1/16 -> 1/(1 + 1/16) = 16/17
        (0.0, 0.05, 4.0, 1.0),  # no collision
        (0.10, 0.05, 2.0, 1 / 5),  # 2^2 = 4 -> 1/5
        (1.0, 0.10, 4.0, 1 / 10001),  # 10^4 = 10000
    ],
)
def test_f_saf(m_cr, tau_s, beta, expected):
    assert scores(tau_S=tau_s, beta=beta, M_cr=m_cr)["F_saf"] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("m_sr", [0.0, 0.9, 1.0])
def test_f_suc_is_the_success_rate(m_sr):
    assert scores(M_sr=m_sr)["F_suc"] == m_sr


@pytest.mark.parametrize(
    ("m_dr", "m_md", "kw", "expected"),
    [
        (0.0, 0.5, {}, 1.0),  # 0.5 * 1^10 + 0.5 * clip(0.5/0.5) = 1
        # 0.5 * 0.9^10 + 0.5 * 0.25/0.5 = 0.5 * 0.3486784401 + 0.25
        (0.1, 0.25, {}, 0.17433922005 + 0.25),
        # 0.5 * 0.5^10 + 0.5 * clip(1.0/0.5 = 2 -> 1) = 0.5/1024 + 0.5
        (0.5, 1.0, {}, 0.00048828125 + 0.5),
        (0.2, 0.1, {"lam": 1.0}, 0.8**10),  # only the rate term: 0.1073741824
        (0.2, 0.1, {"lam": 0.0}, 0.2),  # only the distance term: 0.1 / 0.5
        (0.0, 0.1, {"tau_md": 0.2}, 0.5 + 0.25),  # 0.5 + 0.5 * 0.1/0.2
        (0.0, -0.1, {}, 0.5),  # clip(-0.2) -> 0
        (0.0, NAN, {}, 0.5),  # no non-collision episode: distance term 0
        (NAN, 0.5, {}, 0.5),  # no step at all: rate term 0
    ],
)
def test_f_comf(m_dr, m_md, kw, expected):
    assert scores(M_dr=m_dr, M_md=m_md, **kw)["F_comf"] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    ("m_cdr", "gamma", "expected"),
    [
        (0.0, 10.0, 1.0),
        (0.1, 10.0, 0.3486784401),  # 0.9^10
        (0.5, 10.0, 1 / 1024),  # 0.5^10
        (0.5, 2.0, 0.25),  # 0.5^2
        (1.0, 10.0, 0.0),
        (NAN, 10.0, 0.0),  # no window in any episode
    ],
)
def test_f_traj(m_cdr, gamma, expected):
    assert scores(M_cdr=m_cdr, gamma=gamma)["F_traj"] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    ("m_at", "t_star", "expected"),
    [
        (10.0, 8.0, 0.8),  # 8 / 10
        (16.0, 8.0, 0.5),
        (8.0, 8.0, 1.0),
        (7.5, 8.0, 1.0),  # 8 / 7.5 > 1 -> clipped
        (NAN, 8.0, 0.0),  # no success
        (NAN, NAN, 0.0),
    ],
)
def test_f_effic(m_at, t_star, expected):
    assert scores(M_at=m_at, T_star=t_star)["F_effic"] == pytest.approx(expected, rel=1e-12)


def test_t_star_defaults_to_the_metrics_value():
    m = metrics(M_at=10.0, T_star=8.0)
    assert score(m, tau_S=0.05)["F_effic"] == pytest.approx(0.8)
    assert score(m, tau_S=0.05, T_star=5.0)["F_effic"] == pytest.approx(0.5)


def test_composite_mixed_seed():
    s = scores(M_cr=0.05, M_sr=0.9, M_dr=0.1, M_md=0.25, M_cdr=0.1, M_at=10.0)
    # F_saf 0.5, F_suc 0.9, F_comf 0.42433922005, F_traj 0.3486784401, F_effic 0.8
    # F = 0.4*0.5 + 0.25*0.9 + 0.15*0.42433922005 + 0.12*0.3486784401 + 0.08*0.8
    #   = 0.2 + 0.225 + 0.0636508830075 + 0.041841412812 + 0.064 = 0.5944922958195
    assert s["F"] == pytest.approx(0.5944922958195, rel=1e-12)


def test_composite_perfect_seed():
    s = scores(M_md=0.6)
    assert s == pytest.approx(
        {"F_saf": 1.0, "F_suc": 1.0, "F_comf": 1.0, "F_traj": 1.0, "F_effic": 1.0, "F": 1.0}
    )


def test_composite_frozen_robot():
    # Never collides, never arrives, never moves: no success (M_at nan), no window (M_cdr nan)
    s = scores(M_sr=0.0, M_dr=0.0, M_md=0.5, M_cdr=NAN, M_at=NAN)
    assert (s["F_saf"], s["F_suc"], s["F_comf"], s["F_traj"], s["F_effic"]) == (1, 0, 1, 0, 0)
    assert s["F"] == pytest.approx(0.4 + 0.15)  # 0.4 * 1 + 0.15 * 1


def test_composite_all_collisions():
    s = scores(tau_S=0.1, M_cr=1.0, M_sr=0.0, M_dr=0.2, M_md=NAN, M_cdr=0.0, M_at=NAN)
    # F_saf = 1/10001; F_comf = 0.5 * 0.8^10 = 0.0536870912; F_traj = 1; F_effic = 0
    # F = 0.4/10001 + 0.15*0.0536870912 + 0.12 = 0.0000399960004 + 0.00805306368 + 0.12
    assert s["F_comf"] == pytest.approx(0.0536870912, rel=1e-12)
    assert s["F"] == pytest.approx(0.0000399960004 + 0.00805306368 + 0.12, rel=1e-10)


def test_composite_from_records():
    s = 0.25
    corner = [(0, 0), (s, 0), (2 * s, 0), (2 * s, s), (2 * s, 2 * s)]

    def rec(outcome, d, pos=None, time=10.0):
        pos = [(i * s, 0) for i in range(len(d) + 1)] if pos is None else pos
        return EpisodeRecord(np.array(pos, float), np.array(d, float), outcome, time, 8.0)

    records = [
        rec("success", [1.0, 0.4, 0.0, math.inf], corner, 10.0),
        rec("success", [0.5, 0.6, 0.49], time=12.0),
        rec("collision", [0.2, -0.1], time=3.0),
        rec("timeout", [math.inf] * 3, time=50.0),
    ]
    # tests/test_metrics.py::test_compute_metrics_by_hand: M_sr 1/2, M_cr 1/4, M_dr 1/3,
    # M_md 0.245, M_cdr 1/3, M_at 11, T* 8
    out = score(compute_metrics(records), tau_S=0.25)
    f_saf = 0.5  # (0.25 / 0.25)^4 = 1
    f_comf = 0.5 * (2 / 3) ** 10 + 0.5 * 0.49  # (1 - 1/3)^10 = 1024/59049; 0.245/0.5
    f_traj = (2 / 3) ** 10
    f_effic = 8 / 11
    assert out["F_comf"] == pytest.approx(f_comf, rel=1e-12)
    assert out["F_traj"] == pytest.approx(1024 / 59049, rel=1e-12)
    expected = 0.4 * f_saf + 0.25 * 0.5 + 0.15 * f_comf + 0.12 * f_traj + 0.08 * f_effic
    assert out["F"] == pytest.approx(expected, rel=1e-12)


def test_custom_weights():
    only_safety = Weights(saf=1.0, suc=0.0, comf=0.0, traj=0.0, effic=0.0)
    s = scores(M_cr=0.05, M_sr=0.0, weights=only_safety)
    assert s["F"] == s["F_saf"] == 0.5


def test_default_weights_sum_to_one():
    w = DEFAULT_WEIGHTS
    assert (w.saf, w.suc, w.comf, w.traj, w.effic) == (0.40, 0.25, 0.15, 0.12, 0.08)
    assert math.fsum(dataclasses.astuple(w)) == pytest.approx(1.0, abs=1e-12)


def test_weights_must_sum_to_one_and_be_non_negative():
    with pytest.raises(ValueError, match="sum to 1"):
        Weights(saf=0.5)  # 0.5 + 0.25 + 0.15 + 0.12 + 0.08 = 1.1
    with pytest.raises(ValueError, match=">= 0"):
        Weights(saf=0.6, suc=-0.2, comf=0.3, traj=0.2, effic=0.1)


def test_score_params_are_documented():
    rows = {r["name"]: r for r in describe(ScoreParams)}
    assert {n: r["default"] for n, r in rows.items()} == {
        "tau_S": None, "beta": 4.0, "gamma": 10.0, "lam": 0.5, "tau_md": 0.5,
    }  # fmt: skip
    assert rows["tau_md"]["unit"] == "m"
    assert all(r["doc"] for r in rows.values())


def test_invalid_parameters_and_rates():
    with pytest.raises(ConfigError, match="tau_S: must be > 0"):
        scores(tau_S=0.0)
    with pytest.raises(ConfigError, match="lam: must be <= 1"):
        scores(lam=1.5)
    with pytest.raises(ValueError, match="M_sr"):
        scores(M_sr=NAN)
    with pytest.raises(ValueError, match="M_cr"):
        scores(M_cr=1.5)
    with pytest.raises(ValueError, match="M_at"):
        scores(M_at=0.0)


def test_scores_stay_in_unit_interval():
    rng = np.random.default_rng(0)
    for _ in range(200):
        m_sr, m_cr = rng.dirichlet([1, 1, 1])[:2]
        s = score(
            {
                "M_sr": m_sr,
                "M_cr": m_cr,
                "M_dr": rng.uniform(),
                "M_md": rng.uniform(-0.1, 2.0),
                "M_cdr": rng.uniform(),
                "M_at": rng.uniform(5.0, 50.0),
            },
            tau_S=0.05,
            T_star=8.0,
        )
        assert all(0.0 <= v <= 1.0 for v in s.values())


def test_t_quantile_table_and_expansion():
    assert t_quantile_975(1) == pytest.approx(12.7062047362)
    assert t_quantile_975(9) == pytest.approx(2.2621571628)
    assert t_quantile_975(30) == pytest.approx(2.0422724563)
    # Above the table: the expansion continues it, decreasing toward z = 1.95996
    values = [t_quantile_975(df) for df in range(1, 200)]
    assert all(a > b for a, b in zip(values, values[1:], strict=False))
    assert t_quantile_975(10**6) == pytest.approx(1.959963984540054, abs=1e-5)
    with pytest.raises(ValueError):
        t_quantile_975(0)


def test_t_quantile_matches_scipy():
    stats = pytest.importorskip("scipy.stats")
    for df in [1, 2, 5, 30, 31, 40, 100, 1000]:
        assert t_quantile_975(df) == pytest.approx(stats.t.ppf(0.975, df), abs=1e-6)


def test_aggregate_by_hand():
    out = aggregate([{"F": 0.5, "M_at": 10.0}, {"F": 0.7, "M_at": NAN}, {"F": 0.9, "M_at": 14.0}])
    assert list(out) == ["F", "M_at"]
    # F: mean 0.7; std = sqrt((0.2^2 + 0 + 0.2^2) / 2) = 0.2;
    # ci95 = t(0.975, 2) * 0.2 / sqrt(3) = 4.3026527297 * 0.2 / sqrt(3)
    assert isinstance(out["F"], Summary)
    assert out["F"] == pytest.approx((0.7, 0.2, 4.3026527297 * 0.2 / math.sqrt(3)))
    # M_at: the nan seed is left out: [10, 14], mean 12, std = sqrt((4 + 4) / 1) = 2 sqrt(2);
    # ci95 = t(0.975, 1) * 2 sqrt(2) / sqrt(2) = 12.7062047362 * 2
    assert out["M_at"] == pytest.approx((12.0, 2 * math.sqrt(2), 2 * 12.7062047362))


def test_aggregate_with_few_values():
    out = aggregate([{"F": 0.4, "M_md": NAN}, {"F": 0.4}])
    assert out["F"] == (0.4, 0.0, 0.0)  # identical seeds: no spread
    assert all(math.isnan(v) for v in out["M_md"])  # no value at all
    one = aggregate([{"F": 0.4}])["F"]
    assert one.mean == 0.4 and math.isnan(one.std) and math.isnan(one.ci95)
    assert aggregate([]) == {}


def test_rank_by_mean_f_then_name():
    rows = [
        {"name": "b", "F": Summary(0.5, 0.1, 0.2)},
        {"name": "d", "F": Summary(NAN, NAN, NAN)},
        {"name": "a", "F": Summary(0.5, 0.3, 0.4)},
        {"name": "c", "F": 0.7},
        {"name": "e", "F": 0.1},
    ]
    assert [r["name"] for r in rank(rows)] == ["c", "a", "b", "e", "d"]
    assert [r["name"] for r in rows] == ["b", "d", "a", "c", "e"]  # input untouched
    by_safety = rank([{"name": "x", "F_saf": 0.2}, {"name": "y", "F_saf": 0.9}], key="F_saf")
    assert [r["name"] for r in by_safety] == ["y", "x"]
