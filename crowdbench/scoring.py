"""The ``F_*`` scores and the composite ``F`` of docs/definitions.md §4; aggregation and ranking.

Pure functions: one seed's metrics (from :func:`crowdbench.metrics.compute_metrics`) in,
scores in [0, 1] out, higher is better.

Undefined metrics. A metric is ``nan`` when the seed gave nothing to measure it on; the
score term built on it is then 0, the worst value, so that a planner never gains from what
it failed to show:

* ``M_at`` or ``T*`` ``nan`` (no success): ``F_effic = 0``.
* ``M_md`` ``nan`` (every episode collided, or none sensed a human): the distance term of
  ``F_comf`` is 0.
* ``M_dr`` ``nan`` (no episode has a step): the discomfort-rate term of ``F_comf`` is 0.
* ``M_cdr`` ``nan`` (no episode has a four-point window: the robot never made three
  distinct moves in any episode): ``F_traj = 0``. A robot that freezes already scores
  ``F_saf = 1``; giving it a perfect trajectory score too would reward not moving.

``M_sr`` and ``M_cr`` are always defined for ``E >= 1`` and must be finite.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from crowdbench.config import build, param

WEIGHT_SUM_TOLERANCE = 1e-9
"""How far from 1 the sum of :class:`Weights` may be (float rounding of decimal weights)."""


@dataclasses.dataclass(frozen=True)
class Weights:
    """Weights of the composite ``F`` (docs/definitions.md §4): non-negative, summing to 1."""

    saf: float = param(0.40, doc="weight of F_saf (safety)", ge=0.0, le=1.0)
    suc: float = param(0.25, doc="weight of F_suc (success)", ge=0.0, le=1.0)
    comf: float = param(0.15, doc="weight of F_comf (comfort)", ge=0.0, le=1.0)
    traj: float = param(0.12, doc="weight of F_traj (trajectory smoothness)", ge=0.0, le=1.0)
    effic: float = param(0.08, doc="weight of F_effic (efficiency)", ge=0.0, le=1.0)

    def __post_init__(self) -> None:
        values = dataclasses.astuple(self)
        if not all(math.isfinite(w) and w >= 0.0 for w in values):
            raise ValueError(f"weights must be finite and >= 0, got {values}")
        total = math.fsum(values)
        if not math.isclose(total, 1.0, rel_tol=0.0, abs_tol=WEIGHT_SUM_TOLERANCE):
            raise ValueError(f"weights must sum to 1, got {total!r} ({values})")


DEFAULT_WEIGHTS = Weights()


@dataclasses.dataclass(frozen=True)
class ScoreParams:
    """Parameters of the scores (docs/definitions.md §4)."""

    tau_S: float = param(
        doc="collision rate at which F_saf = 0.5; 0.05 low density, 0.1 high density",
        unit="fraction",
        gt=0.0,
    )
    beta: float = param(4.0, doc="steepness of F_saf around tau_S", gt=0.0)
    gamma: float = param(10.0, doc="exponent of the rate penalties in F_comf and F_traj", gt=0.0)
    lam: float = param(
        0.5, doc="share of the discomfort-rate term in F_comf (the rest: distance)", ge=0.0, le=1.0
    )
    tau_md: float = param(
        0.5, doc="mean minimum distance at and above which the distance term is 1", unit="m", gt=0.0
    )


_SCORE_DEFAULTS: dict[str, Any] = {
    f.name: f.default
    for f in dataclasses.fields(ScoreParams)
    if f.default is not dataclasses.MISSING
}


def score(
    metrics: Mapping[str, float],
    *,
    tau_S: float,
    T_star: float | None = None,
    beta: float = _SCORE_DEFAULTS["beta"],
    gamma: float = _SCORE_DEFAULTS["gamma"],
    lam: float = _SCORE_DEFAULTS["lam"],
    tau_md: float = _SCORE_DEFAULTS["tau_md"],
    weights: Weights = DEFAULT_WEIGHTS,
) -> dict[str, float]:
    """Scores of one seed from its metrics (docs/definitions.md §4); see the module doc for ``nan``.

    Args:
        metrics: ``M_sr``, ``M_cr``, ``M_dr``, ``M_md`` (m), ``M_cdr``, ``M_at`` (s), rates as
            fractions; ``T_star`` (s) too when the argument ``T_star`` is not given.
        tau_S: collision-rate scale of ``F_saf`` (fraction), a suite parameter.
        T_star: optimal time (s) for ``F_effic``; default ``metrics["T_star"]``.
        beta: steepness of ``F_saf``.
        gamma: exponent of the rate penalties in ``F_comf`` and ``F_traj``.
        lam: share of the discomfort-rate term in ``F_comf``.
        tau_md: distance scale of ``F_comf`` (m).
        weights: weights of the composite.

    Returns:
        ``F_saf``, ``F_suc``, ``F_comf``, ``F_traj``, ``F_effic`` and ``F``, each in [0, 1].
    """
    p = build(
        ScoreParams,
        {"tau_S": tau_S, "beta": beta, "gamma": gamma, "lam": lam, "tau_md": tau_md},
        "score()",
    )
    m_sr = _rate(metrics, "M_sr")
    m_cr = _rate(metrics, "M_cr")
    m_dr = float(metrics["M_dr"])
    m_md = float(metrics["M_md"])
    m_cdr = float(metrics["M_cdr"])
    m_at = float(metrics["M_at"])
    t_star = float(metrics["T_star"] if T_star is None else T_star)

    # F_saf = 1 / (1 + (M_cr / tau_S)^beta)
    f_saf = 1.0 / (1.0 + (m_cr / p.tau_S) ** p.beta)
    # F_suc = M_sr
    f_suc = m_sr
    # F_comf = lam (1 - M_dr)^gamma + (1 - lam) clip(M_md / tau_md, 0, 1); nan term -> 0
    rate_term = 0.0 if math.isnan(m_dr) else (1.0 - m_dr) ** p.gamma
    dist_term = 0.0 if math.isnan(m_md) else min(1.0, max(0.0, m_md / p.tau_md))
    f_comf = p.lam * rate_term + (1.0 - p.lam) * dist_term
    # F_traj = (1 - M_cdr)^gamma; no window anywhere -> 0
    f_traj = 0.0 if math.isnan(m_cdr) else (1.0 - m_cdr) ** p.gamma
    # F_effic = min(1, T* / M_at); no success -> 0
    if math.isnan(m_at) or math.isnan(t_star):
        f_effic = 0.0
    elif m_at <= 0.0:
        raise ValueError(f"M_at: mean success time must be > 0 s, got {m_at!r}")
    else:
        f_effic = min(1.0, t_star / m_at)
    # F = 0.40 F_saf + 0.25 F_suc + 0.15 F_comf + 0.12 F_traj + 0.08 F_effic (default weights)
    f = (
        weights.saf * f_saf
        + weights.suc * f_suc
        + weights.comf * f_comf
        + weights.traj * f_traj
        + weights.effic * f_effic
    )
    return {
        "F_saf": f_saf,
        "F_suc": f_suc,
        "F_comf": f_comf,
        "F_traj": f_traj,
        "F_effic": f_effic,
        "F": f,
    }


def _rate(metrics: Mapping[str, float], key: str) -> float:
    value = float(metrics[key])
    if not 0.0 <= value <= 1.0:  # also rejects nan
        raise ValueError(f"{key}: expected a fraction in [0, 1], got {value!r}")
    return value


class Summary(NamedTuple):
    """Spread of one quantity over seeds."""

    mean: float
    """Mean over the seeds where the quantity is defined."""
    std: float
    """Sample standard deviation (``ddof = 1``); ``nan`` with fewer than two values."""
    ci95: float
    """Half-width of the 95 % confidence interval of the mean, ``t_{0.975, n-1} std / sqrt(n)``."""


# t_{0.975, df} for df = 1 .. 30 (two-sided 95 %)
_T975 = (
    12.7062047362, 4.3026527297, 3.1824463053, 2.7764451052, 2.5705818356,
    2.4469118511, 2.3646242516, 2.3060041352, 2.2621571628, 2.2281388520,
    2.2009851601, 2.1788128297, 2.1603686565, 2.1447866879, 2.1314495456,
    2.1199052992, 2.1098155778, 2.1009220402, 2.0930240544, 2.0859634473,
    2.0796138447, 2.0738730679, 2.0686576104, 2.0638985616, 2.0595385528,
    2.0555294386, 2.0518305165, 2.0484071418, 2.0452296421, 2.0422724563,
)  # fmt: skip
_Z975 = 1.959963984540054


def t_quantile_975(df: int) -> float:
    """Return the 0.975 quantile of Student's t with ``df`` degrees of freedom (``df >= 1``).

    A table for ``df <= 30``; above, the Cornish-Fisher expansion in ``1 / df``
    (Abramowitz & Stegun 26.7.5), accurate to better than 1e-6 there.
    """
    if df < 1:
        raise ValueError(f"df: must be >= 1, got {df!r}")
    if df <= len(_T975):
        return _T975[df - 1]
    z = _Z975
    g1 = (z**3 + z) / 4.0
    g2 = (5 * z**5 + 16 * z**3 + 3 * z) / 96.0
    g3 = (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / 384.0
    g4 = (79 * z**9 + 776 * z**7 + 1482 * z**5 - 1920 * z**3 - 945 * z) / 92160.0
    return z + g1 / df + g2 / df**2 + g3 / df**3 + g4 / df**4


def aggregate(per_seed: Sequence[Mapping[str, float]]) -> dict[str, Summary]:
    """Mean, standard deviation and 95 % interval half-width over seeds of every key.

    ``nan``-aware: a key's ``nan`` values (and seeds that lack the key) are left out, so
    ``M_at`` is averaged over the seeds that had a success; with no value left the mean is
    ``nan``, with one value ``std`` and ``ci95`` are ``nan``. Keys keep their first-seen
    order.

    Args:
        per_seed: one mapping of metrics and scores per seed.

    Returns:
        ``{key: Summary(mean, std, ci95)}``.
    """
    keys: dict[str, None] = {}
    for row in per_seed:
        keys.update(dict.fromkeys(row))
    out: dict[str, Summary] = {}
    for key in keys:
        values = np.array([float(row.get(key, math.nan)) for row in per_seed], dtype=np.float64)
        values = values[~np.isnan(values)]
        n = values.size
        if n == 0:
            out[key] = Summary(math.nan, math.nan, math.nan)
            continue
        mean = float(values.mean())
        if n == 1:
            out[key] = Summary(mean, math.nan, math.nan)
            continue
        std = float(values.std(ddof=1))
        out[key] = Summary(mean, std, t_quantile_975(n - 1) * std / math.sqrt(n))
    return out


def rank(rows: Sequence[Mapping[str, Any]], key: str = "F") -> list[Mapping[str, Any]]:
    """Leaderboard order: by mean ``key`` descending, ties (and ``nan``, last) by ``name``.

    Args:
        rows: mappings with a ``"name"`` and ``key``, the latter a number or a
            :class:`Summary` (any tuple whose first item is the mean), as
            ``{"name": name, **aggregate(per_seed)}`` gives.
        key: the column to rank by.

    Returns:
        A new list of the same row objects, best first.
    """

    def sort_key(row: Mapping[str, Any]) -> tuple[bool, float, str]:
        value = row[key]
        mean = float(value[0] if isinstance(value, tuple) else value)
        missing = math.isnan(mean)
        return (missing, 0.0 if missing else -mean, str(row["name"]))

    return sorted(rows, key=sort_key)
