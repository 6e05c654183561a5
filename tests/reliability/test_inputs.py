"""Bad input: every case ends in a named error before any compute, exit code 2, one line on
stderr (or one strict-JSON object with --json), no traceback, and a message that quotes at most a
short excerpt of the input.  Cases run through the real top-level app (typer's CliRunner); the
file cases use real files on disk."""

from __future__ import annotations

import sys
import time

import pytest
from typer.testing import CliRunner

from uavgames import cli
from uavgames.core import cli as core_cli
from uavgames.core.jsonio import loads_strict
from uavgames.core.registry import load_scenario

runner = CliRunner()

#: the longest message any case may print: a message never repeats the whole input
MAX_MESSAGE = 2000


def _fails(args, error="ScenarioError", match=None, *, json=True):
    """Run ``args``; assert a named error, exit code 2, no traceback; return the message."""
    res = runner.invoke(cli.app, [*args, "--json"] if json else list(args))
    assert res.exit_code == 2, (args, res.exit_code, res.stdout, res.stderr, res.exception)
    assert "Traceback" not in res.stdout + res.stderr
    if json:
        lines = [ln for ln in res.stdout.splitlines() if ln.strip()]
        assert len(lines) == 1, res.stdout
        out = loads_strict(lines[0])
        assert out["error"] == error, out
        msg = out["message"]
    else:
        assert res.stdout == ""
        err = res.stderr.strip()
        assert err.startswith(f"error: {error}: ") and "\n" not in err, err
        msg = err
    assert len(msg) <= MAX_MESSAGE, len(msg)
    if match is not None:
        assert match in msg, msg
    return msg


# ----------------------------------------------------------------- files that are not scenario files

def test_directory_as_scenario(tmp_path):
    _fails(["run", str(tmp_path)], match="is a directory")


def test_unreadable_file():
    _fails(["run", "/proc/self/mem"], match="cannot be read")  # exists, but reading it is an I/O error


def test_non_utf8_file(tmp_path):
    p = tmp_path / "latin1.yaml"
    p.write_bytes("name: caf\xe9\n".encode("latin-1"))
    _fails(["run", str(p)], match="is not UTF-8")


def test_nul_bytes_in_file(tmp_path):
    p = tmp_path / "nul.yaml"
    p.write_bytes(b"name: x\x00\n")
    _fails(["run", str(p)], match="NUL bytes")


def test_nul_byte_in_the_argument():
    _fails(["run", "single-circle\x00"], match="NUL byte")


def test_file_too_large(tmp_path):
    p = tmp_path / "big.yaml"
    p.write_text("name: big\ndescription: '" + "x" * 1_100_000 + "'\n")
    msg = _fails(["run", str(p)], match="more than the 1000000")
    assert "xxxx" not in msg


def test_binary_png_as_scenario(tmp_path):
    p = tmp_path / "fig.yaml"
    p.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    _fails(["run", str(p)])


def test_missing_file_and_path_like_builtin(tmp_path):
    _fails(["run", str(tmp_path / "nope.yaml")], match="neither a file nor a built-in name")
    _fails(["run", "../scenarios/single-circle"], match="neither a file nor a built-in name")


# ----------------------------------------------------------------- YAML that is not one plain mapping

def test_duplicate_key(tmp_path):
    p = tmp_path / "dup.yaml"
    p.write_text("name: a\nsim:\n  t_final: 10\n  t_final: 20\n")
    _fails(["run", str(p)], match="duplicate key 't_final'")


def test_duplicate_top_level_key(tmp_path):
    p = tmp_path / "dup.yaml"
    p.write_text("name: a\nname: b\n")
    _fails(["run", str(p)], match="duplicate key 'name'")


def test_alias_bomb_is_refused_fast(tmp_path):
    rows = ["a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    for prev, cur in zip("abcdefgh", "bcdefghi"):
        rows.append(f"{cur}: &{cur} [" + ", ".join([f"*{prev}"] * 9) + "]")
    p = tmp_path / "bomb.yaml"
    p.write_text("\n".join(rows) + "\nname: x\n")
    assert p.stat().st_size < 1000
    t0 = time.monotonic()
    _fails(["run", str(p)], match="expands to")
    assert time.monotonic() - t0 < 10  # bounded work; the unbounded version never finishes


def test_recursive_alias(tmp_path):
    p = tmp_path / "rec.yaml"
    p.write_text("name: x\nsim: &s {t_final: 1, again: *s}\n")
    _fails(["run", str(p)], match="contains it")


def test_top_level_not_a_mapping(tmp_path):
    p = tmp_path / "list.yaml"
    p.write_text("- name: x\n")
    _fails(["run", str(p)], match="must be a mapping")


def test_invalid_yaml_message_is_one_line(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("name: [unclosed\n")
    msg = _fails(["run", str(p)], json=False, match="not valid YAML")
    assert "\n" not in msg


# ----------------------------------------------------------------- strict types

@pytest.mark.parametrize("override, field", [
    ("vehicle.mass=true", "vehicle.mass"),
    ("vehicle.mass='0.5'", "vehicle.mass"),
    ("sim.t_final=false", "sim.t_final"),
    ("gains.K1=[1, true, 1]", "gains.K1.1"),
    ("trajectory.z=yes", "trajectory.z"),
])
def test_a_bool_or_a_string_is_not_a_number(override, field):
    _fails(["run", "single-circle", "--set", override], match=f"field '{field}'")


@pytest.mark.parametrize("override, field", [
    ("links.seed=1.0", "links.seed"),
    ("links.seed=true", "links.seed"),
    ("seed_form.enabled=1", "seed_form.enabled"),
])
def test_strict_ints_and_bools(override, field):
    _fails(["run", "formation-directed-loss" if "seed=" in override else "formation-directed-delay",
            "--set", override], match=f"field '{field}'")


def test_hinf_strict_int():
    _fails(["run", "hinf-f16", "--set", "seed=0.5"], match="field 'seed'")


# ----------------------------------------------------------------- settings that would be ignored

@pytest.mark.parametrize("scenario, overrides, match", [
    ("formation-directed", ["links.loss.p=0.1"], "links.loss.p has no effect with links.loss.kind: none"),
    ("formation-directed", ["links.loss.kind=bernoulli", "links.loss.p=0.1", "links.loss.p_gb=0.2"],
     "links.loss.p_gb has no effect with links.loss.kind: bernoulli"),
    ("formation-directed", ["links.loss.kind=gilbert-elliott", "links.loss.p=0.1"],
     "links.loss.p has no effect with links.loss.kind: gilbert-elliott"),
    ("formation-directed", ["links.delay.amplitude=0.1"], "links.delay.amplitude has no effect"),
    ("formation-directed", ["links.delay.period=2"], "links.delay.period has no effect"),
    ("formation-directed", ["links.delay.leader=[0.1, 0.1, 0.1]"], "links.delay.leader has no effect"),
    ("formation-directed", ["links.seed=4"], "links.seed has no effect"),
    ("single-circle", ["trajectory.kind=hover"], "have no effect with kind: hover"),
    ("single-circle", ["trajectory.takeoff_duration=2"], "takeoff_duration has no effect with kind: circle"),
])
def test_settings_without_effect_are_errors(scenario, overrides, match):
    args = ["run", scenario]
    for o in overrides:
        args += ["--set", o]
    _fails(args, match=match)


def test_hinf_study_with_dt_beyond_t_final():
    _fails(["run", "hinf-f16", "--set", "dt=20"], match="fewer than 10 samples")


# ----------------------------------------------------------------- physics

@pytest.mark.parametrize("overrides", [
    ["vehicle.mass=5", "vehicle.omega_max=100"],
    ["vehicle.omega_max=100"],
    ["vehicle.k_thrust=1e-9", "vehicle.omega_max=1000"],
])
def test_a_vehicle_that_cannot_lift_itself(overrides):
    args = ["run", "single-circle"]
    for o in overrides:
        args += ["--set", o]
    _fails(args, match="cannot lift itself")


def test_a_vehicle_that_can_lift_itself_is_accepted():
    scn = load_scenario("single-circle", ["vehicle.omega_max=1000"])  # 4 k w^2 = 32 N > m g = 4.6 N
    assert scn.vehicle.omega_max == 1000


# ----------------------------------------------------------------- names used as file stems

@pytest.mark.parametrize("name", ["../../x", "/tmp/abs", "a/b", ".hidden", "with space", "tab\tname", "", "x" * 101])
def test_unsafe_scenario_names(name, tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(f"name: {name!r}\n")
    _fails(["run", str(p), "--out", str(tmp_path / "out")], match="field 'name'")
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


# ----------------------------------------------------------------- messages stay short

def test_bad_formation_field_does_not_print_the_scenario():
    msg = _fails(["run", "formation-directed", "--set", "graph.adjacency=[[0, 0], [1, 0, 0], [0, 1, 0]]"],
                 match="must be square")
    assert "leader" not in msg and "offsets" not in msg


def test_huge_bad_value_is_quoted_as_an_excerpt():
    msg = _fails(["run", "single-circle", "--set", "sim.dt=[" + ", ".join(["1"] * 5000) + "]"], match="sim.dt")
    assert len(msg) < 600


def test_bad_override_syntax():
    _fails(["run", "single-circle", "--set", "sim.t_final"], match="no '='")
    _fails(["run", "single-circle", "--set", "sim..t_final=3"], match="malformed")
    _fails(["run", "single-circle", "--set", "sim.t_final=[1"], match="not valid YAML")


# ----------------------------------------------------------------- plant files

def test_plant_file_errors(tmp_path):
    _fails(["hinf", "design", str(tmp_path)], match="is a directory")
    p = tmp_path / "p.yaml"
    p.write_text("name: p\ngamma: 1\ngamma: 2\n")
    _fails(["hinf", "design", str(p)], match="duplicate key 'gamma'")
    p.write_bytes(b"A: [[\xff]]\n")
    _fails(["hinf", "gamma-star", str(p)], match="is not UTF-8")
    p.write_text("A: [[1]]\nB: [[1]]\nC: [[1]]\nD: [[1]]\nQ: [[1]]\nR: [[1]]\ngamma: true\n")
    _fails(["hinf", "design", str(p)], match="field 'gamma'")


# ----------------------------------------------------------------- a bug is reported, not dumped

def test_unexpected_exception_is_an_internal_error(monkeypatch, tmp_path):
    def broken(scn):
        raise ZeroDivisionError("simulated bug")

    monkeypatch.setattr("uavgames.single.schema.build", broken)  # what SingleScenario.to_domain() calls
    monkeypatch.setattr(sys, "argv", ["uavgames", "run", "single-circle", "--out", str(tmp_path), "--json"])
    msg = _fails(["run", "single-circle", "--out", str(tmp_path)], error="InternalError", match="simulated bug")
    assert "uavgames run single-circle" in msg and "this is a bug" in msg
    path = msg.split("traceback in ")[1].strip()
    text = open(path).read()
    assert "ZeroDivisionError: simulated bug" in text and "Traceback" in text


# ----------------------------------------------------------------- progress off a terminal

def test_progress_lines_off_a_terminal(monkeypatch, tmp_path):
    monkeypatch.setattr(core_cli, "TICK_SECONDS", 0.0)
    res = runner.invoke(cli.app, ["run", "single-circle", "--set", "sim.t_final=2", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("single-circle:")]
    assert len(lines) >= 3 and lines[-1].startswith("single-circle: 100 %")
    for flag in ("--quiet", "--json"):
        res = runner.invoke(cli.app, ["run", "single-circle", "--set", "sim.t_final=2", "--out", str(tmp_path), flag])
        assert res.exit_code == 0 and "single-circle:" not in res.stderr


def test_exponent_without_a_dot_is_a_number(tmp_path):
    """YAML 1.1 reads ``8e-6`` as a string; the loader reads it as the float everybody means."""
    p = tmp_path / "v.yaml"
    p.write_text("name: v\nvehicle: {k_thrust: 8e-6, d_drag: 2E-7}\nsim: {t_final: 1e1}\n")
    scn = load_scenario(p)
    assert (scn.vehicle.k_thrust, scn.vehicle.d_drag, scn.sim.t_final) == (8e-6, 2e-7, 10.0)
    p.write_text("name: v\nvehicle: {k_thrust: '8e-6'}\n")  # quoted: a string, not a number
    _fails(["run", str(p)], match="field 'vehicle.k_thrust'")
