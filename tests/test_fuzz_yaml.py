"""Property tests: mutated suite files and command lines run, or are rejected cleanly.

Hypothesis mutates the shipped YAML suites (wrong types, missing and extra keys, extreme
numbers, NaN, huge counts, bad UTF-8); every case must end in one of two ways: the file loads
and its env runs one step, or it is rejected with ``ConfigError`` (a one-line message naming
the file). Anything else (a traceback of another type, a hang) fails the test. The same
holds for ``crowdbench run``'s arguments: the command starts, or exits 2 with one line.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
from pathlib import Path

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import crowdbench
from crowdbench.config import ConfigError
from crowdbench.scenario import load, shipped_suites

SUITES = {name: yaml.safe_load(path.read_text()) for name, path in shipped_suites().items()}

JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**12), max_value=10**12),
    st.sampled_from([0, -1, 1, 2, 10**6, 10**9, 1001, 5000]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-308, 0.0, -0.0]),
    st.text(max_size=12),
    st.lists(st.floats(min_value=-1e6, max_value=1e6), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
)


def _paths(node, prefix=()):
    """Every key path of a nested YAML document."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


def _set(doc, path, value, delete=False):
    node = doc
    for p in path[:-1]:
        node = node[p]
    if delete and isinstance(node, dict):
        node.pop(path[-1], None)
    else:
        node[path[-1]] = value


@st.composite
def mutated(draw):
    name = draw(st.sampled_from(sorted(SUITES)))
    doc = copy.deepcopy(SUITES[name])
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if p]
        path = draw(st.sampled_from(paths))
        action = draw(st.sampled_from(["replace", "delete", "extra"]))
        if action == "replace":
            _set(doc, path, draw(JUNK))
        elif action == "delete":
            _set(doc, path, None, delete=True)
        else:
            parent = path[:-1]
            node = doc
            for p in parent:
                node = node[p]
            if isinstance(node, dict):
                node[draw(st.text(min_size=1, max_size=8))] = draw(JUNK)
    text = yaml.safe_dump(doc, allow_unicode=True).encode()
    if draw(st.integers(0, 19)) == 0:  # now and then, bytes that are not UTF-8
        cut = draw(st.integers(0, len(text)))
        text = text[:cut] + b"\xff\xfe" + text[cut:]
    return text


@settings(
    max_examples=500,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(mutated())
def test_mutated_suites_run_or_fail_with_config_error(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("fuzz") / "suite.yaml"
    path.write_bytes(text)
    try:
        spec = load(path)
    except ConfigError as exc:
        message = str(exc)
        assert message.startswith(str(path)) and "\n" not in message, message
        return
    env = crowdbench.parallel_env(spec, robot_planner=crowdbench.make_planner("linear"))
    obs, _ = env.reset(seed=0)
    env.step({a: np.zeros(2) for a in env.agents})


NUMBERS = st.one_of(
    st.integers(min_value=-(10**30), max_value=10**30).map(str),
    st.sampled_from(["0", "-1", "1", "2", "1e9", "1e-9", "inf", "-inf", "nan", "0x10", "1_000"]),
    st.sampled_from(["99999999999999999999999", "100001", "10000001", "257", ""]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(st.characters(blacklist_characters="\x00"), max_size=8),
)
PLANNERS = st.one_of(
    st.sampled_from(["linear", "orca", "nope", "faulty:Nope", "x:", ":", "orca:", "orca:=1"]),
    st.sampled_from(["orca:time_horizon=[", "orca:time_horizon=2,", "orca:a=b=c", "linear:x=1"]),
    st.sampled_from(["orca:time_horizon=*a", "orca:time_horizon=!!python/name:os.system"]),
    st.text(max_size=16),
)
# relative names only (the test runs in a fresh folder); no NUL, which no shell can pass
OUTS = st.one_of(
    st.sampled_from(["", " ", "FILE", "FILE/sub", "OK", "OK/a/b"]),
    st.text(st.characters(blacklist_characters="/.\\\x00", codec="utf-8"), max_size=6),
)


@st.composite
def run_arguments(draw):
    argv = ["run", draw(st.sampled_from(["low_density", "high_density", "nope", ""]))]
    for flag in ("--seeds", "--episodes", "--first-seed", "--workers", "--planner-timeout"):
        if draw(st.booleans()):
            argv += [flag, draw(NUMBERS)]
    for _ in range(draw(st.integers(0, 2))):
        argv += ["--planner", draw(PLANNERS)]
    if draw(st.integers(0, 9)):
        argv += ["--out", draw(OUTS)]
    if draw(st.booleans()):
        argv += [draw(st.sampled_from(["--backend", "--address", "--bogus"])), draw(OUTS)]
    return [*argv, "--no-progress"]


@settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(argv=run_arguments())
def test_mutated_run_arguments_run_or_fail_in_one_line(tmp_path_factory, monkeypatch, argv):
    """``crowdbench run`` with hostile arguments: it starts, or says why in one line, exit 2.

    The episodes themselves are not played (``runner.execute_local`` is replaced): what is tested
    is everything the command does before, and that nothing lands outside ``--out``.
    """
    from crowdbench import runner
    from crowdbench.cli import main

    root = tmp_path_factory.mktemp("cli")
    (root / "FILE").write_text("a file, not a folder")
    monkeypatch.chdir(root)
    monkeypatch.setattr(runner, "execute_local", lambda *args, **kwargs: iter(()))
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    message = err.getvalue().strip()
    assert code in (0, 2), (argv, message)
    if code == 2:
        assert len(message.splitlines()) == 1 and "Traceback" not in message, (argv, message)
    out = argv[argv.index("--out") + 1] if "--out" in argv else None
    made = {p.name for p in root.iterdir()} - {"FILE"}
    if code == 0:
        assert out is not None and out.strip() and made <= {Path(out).parts[0]}, (argv, made)
    else:
        assert not (root / "FILE").is_dir()
