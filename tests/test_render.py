"""Figures, animations and the leaderboard page, checked as a person would look at them.

A real episode is run (low density, ORCA and the straight line), drawn, and the PNG is read
back: every disc must be where the records (robot) and an independent replay (humans) put
it, in its colour. The leaderboard page is opened in headless Chromium through chromedriver's
W3C WebDriver HTTP interface (no client package needed), screenshotted, and sorted by a click.
"""

from __future__ import annotations

import argparse
import base64
import io
import json
import math
import re
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from matplotlib import animation
from PIL import Image

import crowdbench
from crowdbench import charts, cli_plot_training, cli_render, render
from crowdbench import leaderboard as lb
from crowdbench.config import ConfigError
from crowdbench.registry import make_planner
from crowdbench.results import RESULTS_NAME, write_manifest
from crowdbench.runner import run_suite
from crowdbench.scenario import resolve_scenario
from crowdbench.sim import CrowdSim

PLANNERS = ["orca_full", "linear"]
COLOR_TOLERANCE = 8  # per channel, of 255: antialiasing and PNG rounding stay well within
SAMPLE = 0.6  # sample the inner 60 % of each disc's radius


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("render")
    spec = resolve_scenario("low_density")
    run_suite(spec, PLANNERS, out, seeds=1, episodes=1, workers=1, progress=False)
    return out


def _records(results: Path) -> dict[str, dict]:
    lines = (results / RESULTS_NAME).read_text().splitlines()
    return {r["planner"]: r for r in map(json.loads, lines)}


def _crowd(planner: str, seed: int = 0, k: int = 0) -> np.ndarray:
    """Every agent's positions (T + 1, A, 2), from a simulation of our own."""
    sim = CrowdSim(resolve_scenario("low_density"), robot_planner=make_planner(planner))
    sim.reset(seed, k)
    out = [sim.positions.copy()]
    while not sim.done:
        sim.step(sim.planned(sim.observations()))
        out.append(sim.positions.copy())
    return np.stack(out)


def _dist_to_polyline(p: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance of points (N, 2) to a polyline (M, 2), same units."""
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.clip(
        np.einsum("nmk,mk->nm", p[:, None] - a[None], ab) / np.maximum((ab**2).sum(1), 1e-12),
        0,
        1,
    )
    closest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(p[:, None] - closest, axis=2).min(axis=1)


def _match_fraction(img, panel, centre, radius, rgb, avoid_px) -> tuple[float, int]:
    """Share of the pixels of the disc's inner part that have colour ``rgb``.

    Pixels near ``avoid_px`` (the robot's path, drawn over the discs) are left out.
    """
    c = panel.to_pixel(centre)
    r_px = abs(panel.to_pixel(np.asarray(centre) + [radius, 0.0])[0] - c[0]) * SAMPLE
    cols, rows = np.meshgrid(
        np.arange(int(c[0] - r_px), int(c[0] + r_px) + 1),
        np.arange(int(c[1] - r_px), int(c[1] + r_px) + 1),
    )
    pix = np.stack([cols.ravel(), rows.ravel()], axis=1).astype(float)
    keep = np.hypot(*(pix + 0.5 - c).T) <= r_px
    keep &= _dist_to_polyline(pix + 0.5, avoid_px) > 9.0  # path: 2.6 pt + 2.2 pt halo
    pix = pix[keep].astype(int)
    if len(pix) == 0:
        return 0.0, 0
    got = img[pix[:, 1], pix[:, 0]].astype(int)
    want = np.round(np.asarray(rgb) * 255).astype(int)
    ok = np.abs(got - want).max(axis=1) <= COLOR_TOLERANCE
    return float(ok.mean()), len(pix)


def test_episode_figure_draws_robot_and_humans_where_they_were(results, tmp_path):
    out = tmp_path / "episode.png"
    fig = render.plot_episode(results, 0, 0, out=out)
    img = np.asarray(Image.open(out).convert("RGB"))
    assert (img.shape[1], img.shape[0]) == fig.size
    assert fig.size[0] > 1000 and fig.size[1] > 600  # two panels at 150 dpi
    assert [p.replay.planner for p in fig.panels] == PLANNERS
    recs = _records(results)
    checked = 0
    for panel in fig.panels:
        rp = panel.replay
        assert rp.matches, rp.deviation
        rec = recs[rp.planner]
        robot = np.asarray(rec["positions"])
        crowd = _crowd(rp.planner)
        np.testing.assert_allclose(np.round(crowd[: len(robot), 0], 5), robot, atol=1e-12)
        np.testing.assert_array_equal(rp.positions, crowd)  # humans: the same as our replay
        steps = panel.instants
        assert steps[0] == 0 and steps[-1] == len(robot) - 1 and len(steps) >= 2
        avoid = panel.to_pixel(robot)
        r = 0.3
        goal, start = np.array([0.0, 4.0]), np.array([0.0, -4.0])
        # every disc in drawing order: the humans instant after instant, then the robot
        discs = []
        for i, step in enumerate(steps):
            strength = render.instant_strength(i, len(steps))
            for h in range(1, crowd.shape[1]):
                discs.append((crowd[step, h], render.disc_color(render.HUMAN_COLOR, strength)))
        for i, step in enumerate(steps):
            strength = render.instant_strength(i, len(steps))
            discs.append((robot[step], render.disc_color(render.ROBOT_COLOR, strength)))
        labels = robot[list(steps)]  # each robot disc has its time written beside it
        for j, (centre, rgb) in enumerate(discs):
            later = np.array([d[0] for d in discs[j + 1 :]]).reshape(-1, 2)
            if len(later) and np.hypot(*(later - centre).T).min() < r + SAMPLE * r:
                continue  # covered by a disc drawn later
            near_label = np.hypot(*(labels - centre).T)
            if ((near_label > 1e-9) & (near_label < 0.9)).any():
                continue  # a robot disc's time label may be over it
            if min(np.hypot(*(centre - goal)), np.hypot(*(centre - start))) < 0.6:
                continue  # the goal star and the start square are drawn on top
            frac, n = _match_fraction(img, panel, centre, r, rgb, avoid)
            if n < 30:
                continue  # almost all of it under the robot's path
            assert frac > 0.9, (rp.planner, j, centre, rgb, frac)
            checked += 1
        # and the last instant's full colours are nowhere else in the panel
        x0, x1, y0, y1 = panel.limits
        (c0, r0), (c1, r1) = panel.to_pixel([[x0, y1], [x1, y0]]).astype(int)
        view = img[r0 + 2 : r1 - 2, c0 + 2 : c1 - 2]
        rows, cols = np.mgrid[r0 + 2 : r1 - 2, c0 + 2 : c1 - 2]
        where = np.stack([cols.ravel(), rows.ravel()], axis=1) + 0.5
        r_px = panel.to_pixel([r, 0.0])[0] - panel.to_pixel([0.0, 0.0])[0]
        last = steps[-1]
        for color, centres in (
            (render.ROBOT_COLOR, robot[last][None]),
            (render.HUMAN_COLOR, crowd[last, 1:]),
        ):
            want = np.round(np.asarray(render.disc_color(color, 1.0)) * 255)
            hit = np.abs(view.reshape(-1, 3) - want).max(axis=1) <= COLOR_TOLERANCE
            assert hit.sum() > 100
            d = np.linalg.norm(where[hit][:, None] - panel.to_pixel(centres)[None], axis=2)
            assert d.min(axis=1).max() <= r_px + 2, color
    assert checked >= 20


def test_episode_figure_path_colour_and_discontinuities():
    # a path with a kink: the windows around it jump in curvature
    pts = np.array([[0.0, 0.1 * i] for i in range(10)] + [[0.1 * i, 0.9] for i in range(1, 10)])
    pc = render.path_curvature(pts)
    assert pc.n_windows == len(pts) - 3
    assert len(pc.discontinuities) >= 1
    assert len(pc.segments) == len(pts) - 1 and np.isfinite(pc.dk).all()
    # far from the kink the path is straight: dk = 0
    assert pc.dk[2] == 0.0 and pc.dk[-3] == 0.0
    assert render.path_curvature(pts[:3]).n_windows == 0


def test_a_replay_that_differs_from_the_record_is_said(results, tmp_path):
    recs = [json.loads(line) for line in (results / RESULTS_NAME).read_text().splitlines()]
    recs[0]["positions"][5][0] += 0.01
    (tmp_path / RESULTS_NAME).write_text("".join(json.dumps(r) + "\n" for r in recs))
    shutil.copy(results / "scenarios.json", tmp_path / "scenarios.json")
    with pytest.warns(UserWarning, match="replay differs from the record"):
        fig = render.plot_episode(tmp_path, 0, 0, [recs[0]["planner"]], tmp_path / "x.png")
    assert not fig.panels[0].replay.matches
    assert fig.panels[0].replay.deviation == pytest.approx(0.01)
    # a record longer than the replay: drawn as far as the replay goes, and said
    recs[0]["positions"] += [recs[0]["positions"][-1]] * 5
    (tmp_path / RESULTS_NAME).write_text("".join(json.dumps(r) + "\n" for r in recs))
    with pytest.warns(UserWarning, match="differs from the record in length"):
        render.plot_episode(tmp_path, 0, 0, [recs[0]["planner"]], tmp_path / "x.png")
    with pytest.warns(UserWarning, match="differs from the record in length"):
        render.animate_episode(tmp_path, 0, 0, [recs[0]["planner"]], tmp_path / "x.gif", dpi=30)


def test_episode_lookup_errors_are_one_line(results, tmp_path):
    with pytest.raises(ValueError, match="no episode 3:0"):
        render.plot_episode(results, 3, 0, out=tmp_path / "x.png")
    with pytest.raises(ValueError, match="planner 'nope' has no episode"):
        render.plot_episode(results, 0, 0, ["nope"], tmp_path / "x.png")
    with pytest.raises(ConfigError, match="written as"):
        render.plot_episode(results, 0, 0, out=tmp_path / "x.jpg")


def test_animation_gif_has_a_frame_per_step(results, tmp_path):
    out = render.animate_episode(results, 0, 0, ["orca_full"], tmp_path / "ep.gif", dpi=40)
    n_steps = len(_records(results)["orca_full"]["positions"]) - 1
    with Image.open(out) as im:
        assert im.format == "GIF"
        assert 1 < im.n_frames <= n_steps + 1
        assert im.n_frames > n_steps // 2


def test_mp4_without_ffmpeg_is_a_clear_error(results, tmp_path, monkeypatch):
    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    with pytest.raises(ConfigError, match="needs ffmpeg"):
        render.animate_episode(results, 0, 0, out=tmp_path / "ep.mp4")


@pytest.mark.skipif(
    not animation.writers.is_available("ffmpeg"), reason="ffmpeg is not installed (MP4 output)"
)
def test_mp4_with_ffmpeg(results, tmp_path):
    out = render.animate_episode(results, 0, 0, ["linear"], tmp_path / "ep.mp4", dpi=40)
    assert out.stat().st_size > 1000


def test_env_frames_use_the_same_drawing(tmp_path):
    env = crowdbench.parallel_env("low_density", render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    for _ in range(6):
        obs, *_ = env.step({a: obs[a]["goal"] - obs[a]["position"] for a in env.agents})
    frame = env.render()
    assert frame.shape == (render.FRAME_PIXELS, render.FRAME_PIXELS, 3)
    robot = np.round(np.asarray(render.disc_color(render.ROBOT_COLOR, 1.0)) * 255)
    human = np.round(np.asarray(render.disc_color(render.HUMAN_COLOR, 1.0)) * 255)
    assert (np.abs(frame - robot).max(axis=2) <= COLOR_TOLERANCE).sum() > 50
    assert (np.abs(frame - human).max(axis=2) <= COLOR_TOLERANCE).sum() > 5 * 50


def _cli(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="crowdbench")
    sub = parser.add_subparsers(dest="command", required=True)
    cli_render.add_parser(sub)
    cli_plot_training.add_parser(sub)
    return parser.parse_args(argv)


def test_cli_render(results, tmp_path, capsys):
    out = tmp_path / "fig.png"
    argv = ["render", str(results), "--episode", "0:0", "--planner", "linear", "--out", str(out)]
    args = _cli(*argv)
    assert cli_render.run(args) == 0
    assert out.exists() and "wrote" in capsys.readouterr().out
    gif = tmp_path / "fig.gif"
    args = _cli(
        "render", str(results / RESULTS_NAME), "--episode", "0:0", "--planner", "linear",
        "--animate", "--dpi", "30", "--out", str(gif),
    )  # fmt: skip
    assert cli_render.run(args) == 0 and Image.open(gif).n_frames > 1
    with pytest.raises(ConfigError, match="animation"):
        cli_render.run(_cli("render", str(results), "--episode", "0:0", "--animate",
                               "--out", str(out)))  # fmt: skip
    with pytest.raises(SystemExit):
        _cli("render", str(results), "--episode", "0-0", "--out", str(out))


def _training_run(folder: Path, iterations: int) -> Path:
    """A run folder whose progress log has ``iterations`` rows of 480 env steps."""
    folder.mkdir()
    rows = [
        {"iteration": i, "env_steps": 480 * (i + 1), "episodes": 12, "return": 0.1 * i,
         "success_rate": i / iterations, "collision_rate": 1 - i / iterations}
        for i in range(iterations)
    ]  # fmt: skip
    (folder / "progress.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    return folder


def test_cli_plot_training(tmp_path):
    run = _training_run(tmp_path / "run", 20)
    out = tmp_path / "curves.png"
    assert cli_plot_training.run(_cli("plot-training", str(run), "--out", str(out))) == 0
    assert Image.open(out).size[0] > 500
    with pytest.raises(ConfigError, match="no training log"):
        cli_plot_training.run(_cli("plot-training", str(tmp_path / "none"), "--out", "x.png"))


def _scored(state: str, steps: int, success: float, seed: int = 500, episodes: int = 100) -> dict:
    rates = {"success": success, "collision": 1 - success, "timeout": 0.0, "M_cdr": 0.2, "F": 0.3}
    return {"state": state, "steps": steps, "seed": seed, "episodes": episodes, **rates}


def test_held_out_scores_keep_the_main_protocol_and_one_line_per_state(tmp_path):
    from crowdbench.training.curves import evaluation_protocols, read_evaluations

    assert read_evaluations(tmp_path) == []  # a run never scored
    lines = [
        _scored("step_2000.pt", 2000, 0.5),
        _scored("step_1000.pt", 1000, 0.2),
        _scored("step_1000.pt", 1000, 0.9, episodes=500),  # another protocol: left out
        _scored("last.pt", 2000, 0.5),  # the final snapshot's state, scored again
        _scored("step_3000.pt", 3000, 0.7),
    ]
    (tmp_path / "evaluations.jsonl").write_text(
        "".join(json.dumps(r) + "\n" for r in lines) + '{"torn'
    )
    kept = read_evaluations(tmp_path)
    assert [(r["steps"], r["success"], r["episodes"]) for r in kept] == [
        (1000, 0.2, 100), (2000, 0.5, 100), (3000, 0.7, 100),
    ]  # fmt: skip
    protocols = evaluation_protocols(tmp_path)  # every protocol, most lines first
    assert [[(r["steps"], r["episodes"]) for r in p] for p in protocols] == [
        [(1000, 100), (2000, 100), (3000, 100)], [(1000, 500)],
    ]  # fmt: skip


def test_held_out_scores_average_a_protocol_of_several_seeds_and_leave_out_other_runs(tmp_path):
    from crowdbench.training.curves import evaluation_protocols, protocol_label

    def on(seed: int, state: str, steps: int, success: float) -> dict:
        return {**_scored(state, steps, success, seed=seed, episodes=500), "seeds": [504, 505]}

    lines = [
        on(504, "step_1000.pt", 1000, 0.90), on(505, "step_1000.pt", 1000, 0.96),
        on(504, "step_2000.pt", 2000, 0.80), on(505, "step_2000.pt", 2000, 0.90),
        on(504, "shipped.pt", 1000, 0.90), on(505, "shipped.pt", 1000, 0.96),  # step_1000 again
        on(504, "start.pt", 9000, 0.95), on(505, "start.pt", 9000, 0.97),  # another run's
        _scored("step_1000.pt", 1000, 0.5, seed=502, episodes=500),  # seed 502 alone
    ]  # fmt: skip
    (tmp_path / "evaluations.jsonl").write_text("".join(json.dumps(r) + "\n" for r in lines))
    two, one = evaluation_protocols(tmp_path)
    assert [(r["steps"], r["success"], r["collision"]) for r in two] == [
        (1000, pytest.approx(0.93), pytest.approx(0.07)),
        (2000, pytest.approx(0.85), pytest.approx(0.15)),
    ]  # fmt: skip
    assert protocol_label(two[0]) == "2 x 500 ep. of seeds 504-505"
    assert [(r["steps"], r["success"]) for r in one] == [(1000, 0.5)]
    assert protocol_label(one[0]) == "500 ep. of seed 502"


def test_plot_training_draws_held_out_scores_and_stops_where_asked(tmp_path):
    run = _training_run(tmp_path / "run", 40)
    (run / "evaluations.jsonl").write_text(
        "".join(json.dumps(_scored(f"step_{k}.pt", k, k / 20000)) + "\n" for k in (4800, 9600))
    )
    whole, cut = tmp_path / "whole.png", tmp_path / "cut.png"
    assert cli_plot_training.run(_cli("plot-training", str(run), "--out", str(whole))) == 0
    argv = ["plot-training", str(run), "--out", str(cut), "--until", "9600", "--exported", "4800"]
    assert cli_plot_training.run(_cli(*argv)) == 0
    a, b = (np.asarray(Image.open(p).convert("RGB"), dtype=int) for p in (whole, cut))
    assert a.shape == b.shape and np.abs(a - b).sum() > 0
    red = np.array([214, 39, 40])  # C3: the held-out points
    assert (np.abs(a - red).max(axis=2) <= COLOR_TOLERANCE).sum() > 20
    green = np.array([44, 160, 44])  # C2: a second protocol's, drawn only when there is one
    assert (np.abs(a - green).max(axis=2) <= COLOR_TOLERANCE).sum() == 0
    with (run / "evaluations.jsonl").open("a") as f:  # the finalist, on 500 episodes
        f.write(json.dumps(_scored("step_9600.pt", 9600, 0.4, episodes=500)) + "\n")
    assert cli_plot_training.run(_cli("plot-training", str(run), "--out", str(whole))) == 0
    c = np.asarray(Image.open(whole).convert("RGB"), dtype=int)
    assert (np.abs(c - green).max(axis=2) <= COLOR_TOLERANCE).sum() > 10
    with pytest.raises(ConfigError, match="--until 0: env steps must be positive"):
        cli_plot_training.run(_cli("plot-training", str(run), "--out", str(cut), "--until", "0"))


def test_plot_training_compares_several_runs_with_a_colour_a_label(tmp_path):
    runs = [_training_run(tmp_path / f"run{i}", 20 + 10 * i) for i in range(3)]
    for i, run in enumerate(runs[:2]):  # the third never scored: no points, still a curve
        scored = [_scored(f"step_{k}.pt", k, k / 20000 + 0.1 * i) for k in (4800, 9600)]
        (run / "evaluations.jsonl").write_text("".join(json.dumps(r) + "\n" for r in scored))
    out = tmp_path / "compare.png"
    argv = ["plot-training", *map(str, runs), "--out", str(out)]
    argv += ["--label", "one", "--label", "two", "--label", "one"]
    assert cli_plot_training.run(_cli(*argv)) == 0
    image = np.asarray(Image.open(out).convert("RGB"), dtype=int)
    assert image.shape[1] > 1.3 * 1430  # four panels: the held-out F's beside the three
    blue, orange = np.array([31, 119, 180]), np.array([255, 127, 14])  # C0, C1
    green = np.array([44, 160, 44])  # C2
    near = lambda c: (np.abs(image - c).max(axis=2) <= COLOR_TOLERANCE).sum()  # noqa: E731
    assert near(blue) > 100 and near(orange) > 100  # two labels, two colours
    assert near(green) == 0  # the third run shares the first's label
    from crowdbench.training.curves import plot_runs

    alone = plot_runs(runs[2:] * 2, tmp_path / "unscored.png")  # no run scored: three panels
    assert Image.open(alone).size[0] < image.shape[1]
    with pytest.raises(ConfigError, match="--label: 2 given for 3 run"):
        cli_plot_training.run(_cli(*argv[:-2]))
    with pytest.raises(ConfigError, match="--label: 1 given for 1 run"):
        cli_plot_training.run(
            _cli("plot-training", str(runs[0]), "--out", str(out), "--label", "x")
        )
    with pytest.raises(ConfigError, match="no training log"):
        cli_plot_training.run(_cli("plot-training", str(runs[0]), str(tmp_path), "--out", str(out)))


def test_rate_panels_span_the_plotted_rates_not_zero_to_one():
    from crowdbench.training.curves import rate_limits

    assert rate_limits([0.04, 0.06, float("nan")]) == pytest.approx((-0.01, 0.11))
    assert rate_limits([0.9, 0.97, 1.0]) == pytest.approx((0.85, 1.02))  # clipped at the top
    assert rate_limits([0.0, 0.8]) == pytest.approx((-0.02, 0.85))  # and at the bottom
    assert rate_limits([]) == rate_limits([float("nan")]) == (-0.02, 1.02)


SPEC = resolve_scenario("low_density")


def _rec(planner: str, seed: int, k: int, outcome: str) -> dict:
    straight = [[0.0, -4.0 + 0.25 * i] for i in range(33)]
    return {
        "kind": "episode", "suite": SPEC.name, "scenario_hash": SPEC.digest(),
        "planner": planner, "training": None, "seed": seed, "episode": k, "robot": 0,
        "outcome": outcome, "time": 8.0, "optimal_time": 8.0, "positions": straight,
        "distances": [1.0] * 32, "code": {"version": "0.1.0", "commit": "abc"},
    }  # fmt: skip


def _boards(tmp_path: Path) -> list[lb.Board]:
    """Three planners with distinct composites: 1, 0 and 3 collisions in 10 episodes."""
    write_manifest(tmp_path, SPEC)
    manifest = json.loads((tmp_path / "scenarios.json").read_text())
    recs = [
        _rec(name, 0, k, "collision" if k < n else "success")
        for name, n in (("alpha", 1), ("bravo", 0), ("charlie", 3))
        for k in range(10)
    ]
    return lb.build_boards(recs, manifest)


def test_charts_are_embedded_pngs(results, tmp_path):
    boards = _boards(tmp_path)
    page = charts.leaderboard_charts(boards)
    images = re.findall(r"src='data:image/png;base64,([^']+)'", page)
    assert len(images) == 2 * len(boards)
    for data in images:
        with Image.open(io.BytesIO(base64.b64decode(data))) as im:
            assert im.format == "PNG" and im.size[0] > 300
    assert "http" not in page
    assert charts.leaderboard_charts([]) == ""
    # the bars add up to F: the weighted parts of each row
    row = boards[0].rows[0]
    total = sum(w * row.mean(k) for k, w in zip(
        [p[0] for p in charts.PARTS], (0.40, 0.25, 0.15, 0.12, 0.08), strict=True))  # fmt: skip
    assert math.isclose(total, row.mean("F"))


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-quic", "--no-first-run", "--disable-component-update", "--disable-sync",
    "--window-size=1280,1600",
]  # fmt: skip


class WebDriver:
    """The few W3C WebDriver commands the test needs, over HTTP to a chromedriver we start."""

    def __init__(self, driver: str, binary: str, profile: Path) -> None:
        sock = socket.socket()
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
        sock.close()
        self.base = f"http://127.0.0.1:{port}"
        self.proc = subprocess.Popen(
            [driver, f"--port={port}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        self.session = None
        try:
            deadline = time.monotonic() + 20
            while True:
                try:
                    if self._call("GET", "/status")["ready"]:
                        break
                except (OSError, urllib.error.URLError):
                    if time.monotonic() > deadline:
                        raise
                    time.sleep(0.1)
            options = {"binary": binary, "args": [*CHROMIUM_ARGS, f"--user-data-dir={profile}"]}
            caps = {"alwaysMatch": {"browserName": "chrome", "goog:chromeOptions": options}}
            self.session = self._call("POST", "/session", {"capabilities": caps})["sessionId"]
        except BaseException:
            self.close()
            raise

    def _call(self, method: str, path: str, body: dict | None = None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(
            self.base + path, data=data, method=method,
            headers={"Content-Type": "application/json"},
        )  # fmt: skip
        with urllib.request.urlopen(req, timeout=60) as resp:
            return json.loads(resp.read())["value"]

    def cmd(self, method: str, path: str, body: dict | None = None):
        return self._call(method, f"/session/{self.session}{path}", body)

    def js(self, script: str):
        return self.cmd("POST", "/execute/sync", {"script": script, "args": []})

    def click(self, css: str) -> None:
        element = self.cmd("POST", "/element", {"using": "css selector", "value": css})
        self.cmd("POST", f"/element/{next(iter(element.values()))}/click", {})

    def close(self) -> None:
        try:
            if self.session is not None:
                self.cmd("DELETE", "")
        finally:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()


@pytest.mark.skipif(
    CHROMIUM is None or CHROMEDRIVER is None,
    reason="headless Chromium test: needs Debian's chromium and chromium-driver packages "
    "(apt-get install -y chromium chromium-driver)",
)
def test_leaderboard_page_in_headless_chromium(tmp_path):
    boards = _boards(tmp_path)
    lb.write(boards, tmp_path / "board", extra_html=charts.leaderboard_charts(boards))
    page = (tmp_path / "board" / "leaderboard.html").resolve()
    browser = WebDriver(CHROMEDRIVER, CHROMIUM, tmp_path / "profile")
    try:
        browser.cmd("POST", "/url", {"url": page.as_uri()})
        assert browser.js("return document.title") == "crowdbench leaderboard"
        widths = browser.js("return Array.from(document.images).map(i => i.naturalWidth)")
        assert len(widths) == 2 and all(w > 300 for w in widths)  # the charts decoded
        external = "[src^='http'], link[href^='http'], script[src]"
        assert browser.js(f'return document.querySelectorAll("{external}").length') == 0
        shot = tmp_path / "leaderboard.png"
        shot.write_bytes(base64.b64decode(browser.cmd("GET", "/screenshot")))
        with Image.open(shot) as im:
            assert im.size[0] == 1280
            assert np.asarray(im.convert("L")).std() > 10  # not a blank page

        def order() -> list[str]:
            return browser.js(
                "return Array.from(document.querySelectorAll('#board-0 tbody tr'))"
                ".map(r => r.cells[1].textContent)"
            )

        ranked = order()
        assert ranked == ["bravo", "alpha", "charlie"]  # by composite F, best first
        browser.click("#board-0 thead th:nth-child(4)")  # F: ascending on the first click
        assert order() == ranked[::-1]
        browser.click("#board-0 thead th:nth-child(4)")
        assert order() == ranked
        browser.click("#board-0 thead th:nth-child(2)")  # Method: alphabetical
        assert order() == sorted(ranked)
    finally:
        browser.close()


def _relabel(results: Path, dest: Path, **fields: str) -> Path:
    """A copy of ``results`` whose records say ``fields`` (as a hand-edited file would)."""
    dest.mkdir()
    (dest / "scenarios.json").write_text((results / "scenarios.json").read_text())
    lines = [json.dumps({**json.loads(line), **fields}) for line in
             (results / RESULTS_NAME).read_text().splitlines() if '"linear"' in line]  # fmt: skip
    (dest / RESULTS_NAME).write_text("\n".join(lines) + "\n")
    return dest


def test_tex_markup_in_a_planner_label_is_drawn_as_text(results, tmp_path):
    name = "$\\undefinedmacro$"
    copy = _relabel(results, tmp_path / "tex", planner=name)
    out = tmp_path / "fig.png"
    args = _cli("render", str(copy), "--episode", "0:0", "--out", str(out))
    assert cli_render.run(args) == 0 and out.stat().st_size > 0


def test_render_and_verify_never_import_a_module_a_results_file_names(results, tmp_path, capsys):
    from crowdbench.cli import main

    (tmp_path / "planted.py").write_text(
        "from pathlib import Path\nPath(__file__).with_name('IMPORTED').write_text('x')\n"
    )
    copy = _relabel(results, tmp_path / "evil", planner_name="planted:Linear")
    sys.path.insert(0, str(tmp_path))
    try:
        for argv in (
            ["render", str(copy), "--episode", "0:0", "--out", str(tmp_path / "x.png")],
            ["verify", str(copy)],
        ):
            assert main(argv) == 2
            err = capsys.readouterr().err
            assert "'planted:Linear' is not registered" in err and "--allow-import" in err
        assert not (tmp_path / "IMPORTED").exists() and "planted" not in sys.modules
    finally:
        sys.path.remove(str(tmp_path))


def test_a_long_planner_label_is_cut_in_the_middle_and_draws_without_warning(tmp_path):
    import warnings

    path = "intention_gru_traj(checkpoint=runs/probes/time_eval/exports/time02_1000320.pt)"
    cut = charts._label(path)
    assert len(cut) == charts.LABEL_CHARS and cut.startswith("intention_gru_traj(check")
    assert cut.endswith("time02_1000320.pt)") and "\u2026" in cut
    assert charts._label("orca") == "orca"
    write_manifest(tmp_path, SPEC)
    manifest = json.loads((tmp_path / "scenarios.json").read_text())
    names = ["orca"] + [path.replace("02", str(n)) for n in range(4)]
    recs = [{**_rec(name, 0, k, "success"), "training": "high_density"} for name in names
            for k in range(3)]  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # matplotlib's "axes sizes collapsed to zero" among them
        charts.leaderboard_charts(lb.build_boards(recs, manifest))
