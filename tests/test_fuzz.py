"""Fuzzing the public CLI with case-file mutations (issue 19): Hypothesis mutates a coarse
paper-single case (replace a value anywhere, add a key, drop a key, add a design section) and
runs ``flutterquell analyze CASE --out DIR``. For every input:

* no traceback: ``main`` returns an exit status of the documented set and prints one
  ``error:`` line for a failure;
* no hang: each run finishes within a time limit (the bounded inputs make that hold);
* no half-written folder: a failing run leaves no output folder;
* no exit 0 where a reject is right: an unknown key anywhere is exit 2 naming it.

The default run takes a fast sample (20 examples); ``-m slow`` runs 300 and also feeds the
mutations to ``design --no-verify``.
"""
from __future__ import annotations

import copy
import json
import math
import signal
import subprocess
import sys
import tomllib
from contextlib import contextmanager
from importlib import resources

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from flutterquell.cli import main  # noqa: E402

BASE = tomllib.loads(resources.files("flutterquell.design").joinpath("cases/paper-single.toml").read_text())
BASE["mesh"] = {"nx": 4, "ny": 4}
EXIT_CODES = {0, 2, 3, 4}
TIME_LIMIT_S = 120


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(d: dict) -> str:
    """TOML text of a case dict (every value inline; TOML has no null, so None drops the key)."""
    return "".join(f"{json.dumps(k)} = {_toml_value(v)}\n" for k, v in d.items() if v is not None)


def _paths(d, prefix=()):
    """Every (path, value) of a nested dict/list."""
    if isinstance(d, dict):
        for k, v in d.items():
            yield prefix + (k,), v
            yield from _paths(v, prefix + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield prefix + (i,), v
            yield from _paths(v, prefix + (i,))


PATHS = [p for p, _ in _paths(BASE)]
TABLE_PATHS = [()] + [p for p, v in _paths(BASE) if isinstance(v, dict)]

scalars = st.one_of(
    st.integers(min_value=-10**20, max_value=10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e-300, 1e300, 1e9, -0.0, 0.5, 1.0, 200]),
    st.booleans(),
    st.text(max_size=12),
    st.sampled_from(["", "ga", "all", "int", "return", "p1", "auto", "paper", "x" * 300]),
)
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.text(max_size=6), inner, max_size=3)),
                      max_leaves=8)
SECTIONS = ["control", "shunt", "sensor", "simulation", "placement", "reduction", "report", "thermal", "flow"]


def _set(d, path, value):
    for p in path[:-1]:
        d = d[p]
    d[path[-1]] = value


def _del(d, path):
    for p in path[:-1]:
        d = d[p]
    del d[path[-1]]


@st.composite
def mutations(draw):
    """(mutated case dict, an unknown key that must be rejected or None)."""
    d = copy.deepcopy(BASE)
    kind = draw(st.sampled_from(["replace", "replace", "add_key", "drop", "section"]))
    if kind == "replace":
        _set(d, draw(st.sampled_from(PATHS)), draw(values))
    elif kind == "drop":
        path = draw(st.sampled_from(PATHS))
        if isinstance(path[-1], str):
            _del(d, path)
    elif kind == "section":
        d[draw(st.sampled_from(SECTIONS))] = draw(st.one_of(values, st.dictionaries(
            st.sampled_from(["rate_hz", "q", "r", "u_max", "targets", "t_on", "dt", "modes", "kind", "x",
                             "population", "generations", "time", "tolerance"]), values, max_size=3)))
    else:
        table = draw(st.sampled_from(TABLE_PATHS))
        key = "zz_" + draw(st.text(alphabet="abcdefgh", min_size=1, max_size=6))
        target = d
        for p in table:
            target = target[p]
        target[key] = draw(scalars)
        return d, key
    return d, None


@contextmanager
def time_limit(seconds):
    def boom(signum, frame):
        raise TimeoutError(f"no answer within {seconds} s (a hang)")
    old = signal.signal(signal.SIGALRM, boom)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def check_one(tmp_path, d, unknown, capsys, argv_tail=("analyze",)):
    if argv_tail[0] == "design" and isinstance(d, dict) and "envelope" not in d:
        # the single-point law: a valid mutation designs within TIME_LIMIT_S (the default
        # scheduled law takes minutes; this test is about failures leaving no folder)
        d = {**d, "envelope": {"schedule": "none"}}
    f = tmp_path / "case.toml"
    f.write_text(to_toml(d), encoding="utf-8")
    out = tmp_path / "out"
    if argv_tail[0] == "analyze":
        argv = ["analyze", str(f), "--basis", "6", "--out", str(out)]
    else:
        argv = ["design", str(f), "--no-verify", "--out", str(out)]
    with time_limit(TIME_LIMIT_S):
        rc = main(argv)
    err = capsys.readouterr().err
    assert rc in EXIT_CODES, (rc, err)
    if rc != 0:
        assert err.startswith("error:") or "\nerror:" in err, err
        assert not out.exists(), f"a failing run (exit {rc}) left {sorted(p.name for p in out.iterdir())}"
    if unknown is not None:
        assert rc == 2 and unknown in err, (rc, err)
    return rc


FAST = settings(max_examples=20, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
LONG = settings(max_examples=300, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


@FAST
@given(m=mutations())
def test_fuzz_case_mutations_fast_sample(tmp_path_factory, capsys, m):
    check_one(tmp_path_factory.mktemp("fz"), *m, capsys)


@pytest.mark.slow
@LONG
@given(m=mutations())
def test_fuzz_case_mutations_long(tmp_path_factory, capsys, m):
    check_one(tmp_path_factory.mktemp("fz"), *m, capsys)


@pytest.mark.slow
@settings(max_examples=40, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(m=mutations())
def test_fuzz_design_no_half_written_folder(tmp_path_factory, capsys, m):
    check_one(tmp_path_factory.mktemp("fz"), *m, capsys, argv_tail=("design",))


@pytest.mark.parametrize("text", [
    'name = "x"\n[panel\n',
    to_toml({**BASE, "laminate": {**BASE["laminate"], "ply_thickness": 1e300}}),
    to_toml({**BASE, "shunt": {"targets": 5}}),
    "\ufeff" + to_toml({**BASE, "sensor": [{"kind": "displacement", "x": 0.1, "y": 0.1, "noise": "loud"}]}),
])
def test_hostile_cases_in_a_subprocess_exit_2_without_traceback(tmp_path, text):
    f = tmp_path / "c.toml"
    f.write_text(text, encoding="utf-8")
    r = subprocess.run([sys.executable, "-m", "flutterquell.cli", "analyze", str(f)],
                       capture_output=True, text=True, timeout=TIME_LIMIT_S)
    assert r.returncode == 2 and r.stderr.startswith("error:") and "Traceback" not in r.stderr, r.stderr
