"""CLI fuzz: commands drawn from every subcommand's grammar, each option either a benign value or a
hostile one (NaN, ±inf, negative, huge, text where a number goes, paths that are files, folders,
missing or under a file). Every command ends with exit 0, or exit 2 and exactly one line on stderr;
never a traceback (an exception out of ``main`` fails the test); and an exit 0 never prints a
non-finite figure. ``WALKOPT_FUZZ_EXAMPLES`` sets the number of draws (``make fuzz``: many)."""

from __future__ import annotations

import contextlib
import json
import math
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from walkopt.cli import main

EXAMPLES = int(os.environ.get("WALKOPT_FUZZ_EXAMPLES", "30"))
NUMBERS = ["nan", "inf", "-inf", "-5", "0", "1e308", "-1e-300", "abc", "", "1,2", "0x10"]
SHORT = ["--set", "gait.steps=2"]  # benign commands stay cheap: two steps


def paths(base: Path) -> dict[str, str]:
    """Hostile and benign output paths under ``base`` (created by the fixture)."""
    return {
        "file": str(base / "a_file.json"),
        "folder": str(base / "a_folder"),
        "missing": str(base / "new" / "deeper" / "out"),
        "under_file": str(base / "a_file.json" / "x"),
        "empty": "",
    }


@pytest.fixture(scope="module")
def base(tmp_path_factory) -> Path:
    b = tmp_path_factory.mktemp("fuzz")
    (b / "a_file.json").write_text("{}")
    (b / "a_folder").mkdir()
    (b / "bad.toml").write_bytes(b"\xff\xfe not utf-8")
    (b / "good.toml").write_text("[gait]\nsteps = 2\n")
    return b


def option(name: str, benign: list[str], hostile: list[str]) -> st.SearchStrategy[list[str]]:
    """``[name, value]``, or nothing, the value drawn from benign or hostile ones."""
    value = st.sampled_from(benign) | st.sampled_from(hostile)
    return st.one_of(st.just([]), value.map(lambda v: [name, v]))


def sets() -> st.SearchStrategy[list[str]]:
    keys = ["gait.horizon", "gait.steps", "weights.footstep", "push.time", "robot.sole",
            "robot.com_height", "solver.backend", "footsteps.mode", "nonsense.key"]  # fmt: skip
    values = [*NUMBERS, "[[0.1,0.05],[0.1]]", '[["a",1]]', "c", "fixed", "1e300", "10000"]
    pair = st.tuples(st.sampled_from(keys), st.sampled_from(values))
    return st.lists(pair, max_size=2).map(
        lambda ps: [a for k, v in ps for a in ("--set", f"{k}={v}")]
    )


@st.composite
def commands(draw, base: Path) -> list[str]:
    p = paths(base)
    out_dir_benign, out_file_benign = (
        [p["folder"], p["missing"]],
        [p["file"], p["missing"] + ".json"],
    )
    hostile_dir, hostile_file = (
        [p["file"], p["under_file"], p["empty"]],
        [p["folder"], p["under_file"], p["empty"]],
    )
    config = option("--config", [str(base / "good.toml")], [str(base / "bad.toml"), p["folder"], p["missing"]])  # fmt: skip
    cmd = draw(st.sampled_from(["simulate", "push-tolerance", "viability", "map", "sweep",
                                "codegen", "export-qps", "compare", "demo", "bench", "view"]))  # fmt: skip
    argv = [cmd]
    if cmd == "simulate":
        argv += draw(option("--scenario", ["walk", "lateral-push"], ["moonwalk", ""]))
        argv += draw(option("--push-dv", ["0.05"], NUMBERS))
        argv += draw(option("--out", out_dir_benign, hostile_dir))
        argv += draw(option("--json", out_file_benign, hostile_file))
        argv += draw(option("--backend", ["casadi"], ["gpu", ""]))
    elif cmd == "push-tolerance":
        argv += draw(option("--time", ["1.95"], NUMBERS))
        argv += draw(option("--direction", ["lateral"], ["up", "inf"]))
        argv += draw(option("--json", out_file_benign, hostile_file))
    elif cmd == "viability":
        argv += ["--no-tolerance"]
        argv += draw(option("--time", ["1.95"], NUMBERS))
        argv += draw(option("--direction", ["lateral", "45"], NUMBERS))
    elif cmd in ("map", "sweep"):
        argv += ["--no-bound"] if cmd == "map" else ["--grid", draw(st.sampled_from(["weights.jerk=1", "weights.jerk=nan", "bad"]))]  # fmt: skip
        argv += ["--controllers", draw(st.sampled_from(["fixed", ",", "fixed,fixed", "jump"]))]
        argv += ["--workers", draw(st.sampled_from(["1", "0", "-3", "nan"]))]
        argv += ["--out", draw(st.sampled_from([*out_dir_benign, *hostile_dir]))]
        if cmd == "map":
            argv += ["--directions", draw(st.sampled_from(["1", "0", "-1", "1e9", "x"]))]
            argv += ["--times", draw(st.sampled_from(["1.95", "abc", "nan", ","]))]
        else:
            argv += draw(option("--time", ["1.95"], NUMBERS))
    elif cmd == "codegen":
        argv += ["--out", draw(st.sampled_from([*out_dir_benign, *hostile_dir]))]
    elif cmd == "export-qps":
        argv += ["--scenario", "walk", "--out", draw(st.sampled_from([p["missing"] + ".npz", "x.txt", *hostile_file]))]  # fmt: skip
    elif cmd == "compare":
        argv += ["--no-tolerance", "--scenario", "walk"]
        argv += draw(option("--out", out_dir_benign, hostile_dir))
    elif cmd == "view":  # the playback takes a minute: only refused forms are drawn
        apex = [v for v in NUMBERS if v != "0"]  # an apex of 0 m is allowed
        refused = ([["--rate", v] for v in NUMBERS] + [["--apex", v] for v in apex]
                   + [["--video-fps", v] for v in NUMBERS]
                   + [["--html", v] for v in [*hostile_file, "x.txt"]])  # fmt: skip
        argv += ["--scenario", "walk", *draw(st.sampled_from(refused))]
        argv += [] if "--html" in argv else ["--html", p["missing"] + ".html"]
    else:  # demo and bench run for minutes: only their refused forms are drawn
        argv += ["--out" if cmd == "demo" else "--json", draw(st.sampled_from(hostile_dir if cmd == "demo" else hostile_file))]  # fmt: skip
    return argv + draw(config) + draw(sets()) + SHORT


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_every_command_ends_cleanly(base, capsys, data):
    argv = data.draw(commands(base))
    code = main(argv)
    out, err = capsys.readouterr()
    assert code in (0, 2), (argv, code, err)
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("walkopt: error: "), (argv, err)
    else:
        for word in out.replace(",", " ").split():
            with contextlib.suppress(ValueError):  # words that are not numbers
                assert math.isfinite(float(word)), (argv, out)
        if "--json" in argv:
            data_out = json.loads(Path(argv[argv.index("--json") + 1]).read_text())
            assert "NaN" not in json.dumps(data_out) and "Infinity" not in json.dumps(data_out)


NONLINEAR_C = ["simulate", "--backend", "c", "--footsteps", "nonlinear", "--set"]


@pytest.mark.parametrize(
    "argv,fragment",
    [
        (["push-tolerance", "--time", "nan"], "--time"),
        (["viability", "--direction", "inf"], "--direction"),
        (["map", "--times", "abc"], "--times"),
        (["map", "--controllers", ","], "--controllers"),
        (["sweep", "--grid", "weights.jerk=1", "--workers", "0"], "--workers"),
        (["export-qps", "--out", "x.txt"], ".npz"),
        ([*NONLINEAR_C, "nonlinear.solver=ipopt"], "nonlinear.solver"),
        (
            ["simulate", "--footsteps", "nonlinear", "--set", "nonlinear.c_mode=rti"],
            "nonlinear.c_mode",
        ),
        ([*NONLINEAR_C, "nonlinear.max_iter=5000"], "nonlinear.max_iter"),
        (["codegen", "--out", "unused-dir", "--set", "footsteps.mode=nonlinear"], "--mode linear"),
        (["simulate", "--set", "gait.horizon=1"], "gait.horizon"),
        (["simulate", "--set", "gait.horizon=10000"], "gait.horizon"),
        (["simulate", "--set", "gait.steps=100000"], "gait.steps"),
        (["simulate", "--set", "robot.sole=[[0.1,0.05],[0.1]]"], "robot.sole"),
        (["simulate", "--set", "solver.backend=c", "--set", "solver.name=osqp"], "solver.name"),
        (["simulate", "--scenario", "lateral-push", "--set", "push.time=1e308"], "push.time"),
    ],
)
def test_regressions_are_one_line(argv, fragment, capsys):
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and fragment in err[0], err


def test_output_paths_are_checked_before_computing(base, capsys):
    for argv in (["simulate", "--json", str(base / "a_folder")],
                 ["simulate", "--out", str(base / "a_file.json")],
                 ["codegen", "--out", str(base / "a_file.json" / "x")]):  # fmt: skip
        assert main(argv) == 2
    assert "is invalid" in capsys.readouterr().err


def test_a_config_that_is_not_utf8_is_one_line(base, capsys):
    assert main(["simulate", "--config", str(base / "bad.toml")]) == 2
    assert "UTF-8" in capsys.readouterr().err


def test_a_solver_failure_at_the_first_tick_is_a_status(capsys):
    assert main(["simulate", "--set", "weights.footstep=1e300", "--set", "gait.steps=2"]) == 0
    out = capsys.readouterr().out
    assert "fell (solver_failure)" in out and "no tick solved" in out
