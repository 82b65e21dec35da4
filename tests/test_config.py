"""The one walk configuration: the field table, validation, resolve, plain data and files, and the
``cpgait walk`` flags generated from it (``--config FILE`` re-runs)."""

from __future__ import annotations

import json
import math

import pytest

from cpgait.cli import build_parser, main
from cpgait.cli.walk import CLI_ONLY_FLAGS, FLAGS
from cpgait.errors import CpgaitError
from cpgait.pipeline.config import (FIELDS, MAX_STEPS, SECTIONS, WalkConfig, from_dict, load_config,
                                    parameter_names, read_config_file, resolve)

#: Fields deliberately without a ``cpgait walk`` flag (set only in a --config file or a sweep).
FILE_ONLY: set[str] = set()


def _bad_values(spec) -> list:
    """Values outside what ``spec`` allows (each one refused by the field itself)."""
    out: list = []
    choices = spec.choice_list()
    if choices is not None:
        out.append(10**6 + 7 if spec.kind == "int" else "no-such-value")
    elif spec.kind == "bool":
        out.append("yes")
    elif spec.kind == "str":
        out.append(3)
    else:
        if spec.lo is not None:
            out.append(spec.lo if spec.lo_open else spec.lo - 1)
        if spec.hi is not None:
            out.append(spec.hi if spec.hi_open else spec.hi + 1)
        out.append(float("nan") if spec.kind != "int" else 1.5)
        if spec.kind == "pair":
            out = [[v, 0.0] for v in out] + [[1.0]]
    if not spec.optional:
        out.append(None)
    return out


# ---- the table ------------------------------------------------------------------------------------

def test_every_field_has_a_section_help_and_flag():
    assert [s.name for s in FIELDS] == list(parameter_names())
    assert {s.section for s in FIELDS} == set(SECTIONS)
    for s in FIELDS:
        assert s.help and (s.flag is not None or s.name in FILE_ONLY), s.name
        if s.kind in ("float", "pair") and s.choices is None:
            assert s.lo is not None or s.hi is not None or s.name == "mode", f"{s.name}: no range"
    # sections are contiguous in the table (so to_dict keeps the table order)
    order = [s.section for s in FIELDS]
    assert order == sorted(order, key=list(SECTIONS).index)


@pytest.mark.parametrize("spec", FIELDS, ids=lambda s: s.name)
def test_every_field_refuses_what_it_does_not_allow_in_one_line_naming_it(spec):
    for bad in _bad_values(spec):
        with pytest.raises(CpgaitError) as e:
            from_dict({spec.name: bad})
        msg = str(e.value)
        assert msg.startswith(spec.name) and "\n" not in msg, msg
        with pytest.raises(CpgaitError, match="^--my-flag"):
            from_dict({spec.name: bad}, labels={spec.name: "--my-flag"})


def test_defaults_are_valid_and_resolve_is_idempotent():
    cfg = WalkConfig()
    r = resolve(cfg)
    assert resolve(r) is r
    assert r.beta == 0.85 and cfg.beta is None
    assert r.extra == {}


def test_memory_and_time_limits_are_refused_before_anything_runs():
    with pytest.raises(CpgaitError, match=f"at most {MAX_STEPS}"):
        WalkConfig(duration_s=1e6)
    with pytest.raises(CpgaitError, match="control_hz = 1e\\+06: out of range"):
        WalkConfig(control_hz=1e6, duration_s=1.0)
    with pytest.raises(CpgaitError, match="fewer than 2"):
        WalkConfig(duration_s=0.01)


@pytest.mark.parametrize("kw, needle", [
    ({"switch_to": "trot"}, "switch_to and switch_at_s must be given together"),
    ({"switch_to": "trot", "switch_at_s": 20.0}, "after the end"),
    ({"switch_to": "trot", "switch_at_s": 1.0, "temporal": "uv"}, "coupled oscillators"),
    ({"switch_beta": 0.6}, "needs a gait switch"),
    ({"spatial": "ffnn"}, "go together"),
    ({"weights_file": "w.npz"}, "go together"),
    ({"mode": 1.0}, "needs spatial ffnn"),
    ({"ctrnn_file": "c.json"}, "applies to temporal ctrnn"),
    ({"terrain": "uneven"}, "needs the physics backend"),
    ({"payload": "0.3@40,30"}, "needs the physics backend"),
    ({"video": "v.mp4"}, "needs the physics backend"),
    ({"backend": "mujoco", "video": "v.avi"}, ".mp4"),
    ({"backend": "mujoco", "roughness_mm": 5.0}, "applies to terrain uneven"),
    ({"backend": "mujoco", "terrain": "uneven", "slope_rad": 0.1}, "applies to terrain slope"),
    ({"port": "/dev/ttyUSB0"}, "only for backend ssc32"),
    ({"backend": "ssc32", "port": "p", "dry_run": "d"}, "exclude each other"),
])
def test_rules_between_fields(kw, needle):
    with pytest.raises(CpgaitError, match=needle):
        WalkConfig(**kw)


# ---- resolve ---------------------------------------------------------------------------------------

def test_resolve_fills_every_value_the_run_chooses():
    r = resolve(WalkConfig(robot="hexapod", gait="tripod", backend="mujoco", terrain="uneven", seed=4))
    assert (r.beta, r.terrain_seed, r.roughness_mm, r.timestep_s, r.settle_s) == (0.5, 4, 10.0, 0.002, 0.5)
    assert resolve(WalkConfig(backend="mujoco", terrain="slope")).slope_rad == 0.02
    assert resolve(WalkConfig(backend="mujoco", terrain="uneven", seed=4, terrain_seed=9)).terrain_seed == 9
    s = resolve(WalkConfig(backend="ssc32", dry_run="bytes.txt"))
    assert s.baud == 115200 and s.extra == {"baud": 115200, "dry_run": "bytes.txt"}
    # the gait switch keeps beta when the new gait allows it, else takes its default
    assert resolve(WalkConfig(gait="trot", switch_to="wave", switch_at_s=1.0)).switch_beta == 0.5
    assert resolve(WalkConfig(gait="trot", switch_to="crawl", switch_at_s=1.0)).switch_beta == 0.85
    # what only a simulator uses is not recorded for the others
    k = resolve(WalkConfig(timestep_s=0.001, settle_s=0.2))
    assert k.timestep_s is None and k.settle_s is None
    none_left = [name for sec in resolve(WalkConfig(backend="mujoco")).to_dict().values() for name, v in sec.items()
                 if v is None]
    assert "beta" not in none_left and "timestep_s" not in none_left and "settle_s" not in none_left


def test_resolve_checks_what_needs_the_robot():
    with pytest.raises(CpgaitError, match="beta = 0.6 is outside the range \\[0.75, 0.98\\] of gait 'crawl'"):
        resolve(WalkConfig(gait="crawl", beta=0.6))
    with pytest.raises(CpgaitError, match="--switch-beta = 0.9 is outside the range"):
        resolve(WalkConfig(gait="trot", switch_to="trot", switch_at_s=1.0, switch_beta=0.9),
                labels={"switch_beta": "--switch-beta"})
    with pytest.raises(CpgaitError, match="4 legs"):
        resolve(WalkConfig(robot="hexapod", gait="trot"))
    with pytest.raises(CpgaitError, match="not an integer multiple of the physics timestep"):
        resolve(WalkConfig(backend="mujoco", control_hz=300.0))
    assert resolve(WalkConfig(backend="mujoco", control_hz=100.0, timestep_s=0.001)).timestep_s == 0.001
    with pytest.raises(CpgaitError, match="needs port PORT or dry_run FILE"):
        resolve(WalkConfig(backend="ssc32"))


# ---- plain data and files ----------------------------------------------------------------------------

def test_from_dict_round_trips_flat_and_sectioned():
    cfg = resolve(WalkConfig(robot="hexapod", beta=0.8, df_mm=(5, -3), pcrg="ac", backend="mujoco",
                             terrain="uneven", payload="0.3@40,30"))
    d = cfg.to_dict()
    assert list(d) == list(SECTIONS) and d["robot"] == {"robot": "hexapod"} and d["gait"]["beta"] == 0.8
    assert d["spatial"]["df_mm"] == [5.0, -3.0]
    assert from_dict(d) == cfg
    assert from_dict(cfg.to_flat_dict()) == cfg
    assert from_dict(json.loads(json.dumps(d))) == cfg
    mixed = {"robot": "hexapod", "gait": {"beta": 0.8}, "stroke_mm": 50}
    assert from_dict(mixed).beta == 0.8 and from_dict(mixed).robot == "hexapod"
    assert cfg.replace(beta=0.85).beta == 0.85 and cfg.replace(beta=0.85).pcrg == "ac"
    with pytest.raises(CpgaitError, match="'betta' is not a walk parameter; known: robot, gait, beta"):
        from_dict({"betta": 0.8})
    with pytest.raises(CpgaitError, match="'beta' belongs in section \\[gait\\], not \\[spatial\\]"):
        from_dict({"spatial": {"beta": 0.8}})
    with pytest.raises(CpgaitError, match="given twice"):
        from_dict({"beta": 0.8, "gait": {"beta": 0.7}})
    # an older metrics.json: hardware / output options in an "extra" table
    old = from_dict({"backend": "mujoco", "extra": {"video": "v.mp4", "settle_s": 0.1}})
    assert old.video == "v.mp4" and old.settle_s == 0.1 and old.extra == {"video": "v.mp4", "settle_s": 0.1}


def test_integers_and_numbers():
    assert WalkConfig(seed=3.0).seed == 3 and isinstance(WalkConfig(seed=3.0).seed, int)
    assert isinstance(WalkConfig(duration_s=2).duration_s, float)
    for bad in ({"seed": True}, {"seed": 2.5}, {"duration_s": "2"}, {"normalise": 1}, {"df_mm": "1,2"}):
        with pytest.raises(CpgaitError):
            WalkConfig(**bad)


def test_toml_config_file(tmp_path):
    p = tmp_path / "walk.toml"
    p.write_text('[robot]\nrobot = "hexapod"\n[gait]\ngait = "tripod"\nfrequency_hz = 0.6\n'
                 '[spatial]\ndf_mm = [5, 0]\n[run]\nduration_s = 1.5\nseed = 2\n')
    cfg = load_config(p)
    assert (cfg.robot, cfg.gait, cfg.frequency_hz, cfg.df_mm, cfg.duration_s, cfg.seed) == (
        "hexapod", "tripod", 0.6, (5.0, 0.0), 1.5, 2)
    assert resolve(cfg).beta == 0.5
    flat = tmp_path / "flat.toml"
    flat.write_text('robot = "hexapod"\nbeta = 0.8\n')
    assert load_config(flat).beta == 0.8
    bad = tmp_path / "bad.toml"
    bad.write_text('[gait]\nbetta = 0.8\n')
    with pytest.raises(CpgaitError, match="'betta' \\(in \\[gait\\]\\) is not a walk parameter"):
        read_config_file(bad)
    with pytest.raises(CpgaitError, match="does not exist"):
        read_config_file(tmp_path / "none.toml")
    out = tmp_path / "run"
    assert main(["walk", "--config", str(p), "--duration", "1", "--quiet", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["config"]["robot"]["robot"] == "hexapod" and m["config"]["gait"]["beta"] == 0.5
    assert m["config"]["run"]["duration_s"] == 1.0 and m["config"]["run"]["seed"] == 2   # the flag overrides


# ---- the CLI ---------------------------------------------------------------------------------------

def _walk_parser():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sub.choices["walk"]


def test_every_walk_flag_maps_to_a_field_and_every_field_has_a_flag():
    p = _walk_parser()
    options = {o for a in p._actions for o in a.option_strings if o.startswith("--")}
    options -= {"--help", "--no-normalise"}
    assert options == set(FLAGS) | set(CLI_ONLY_FLAGS)
    by_flag = {s.name for specs in FLAGS.values() for s in specs}
    assert by_flag | FILE_ONLY == set(parameter_names())
    assert [s.name for s in FLAGS["--pi-gains"]] == ["pi_kp", "pi_ki"]
    # the historical flag names are kept
    for flag in ("--duration", "--frequency", "--ctrnn", "--weights", "--switch-at", "--transition", "--timestep",
                 "--df-mm", "--pi-gains", "--stroke-mm", "--video", "--dry-run"):
        assert flag in FLAGS


def test_walk_help_groups_by_section_with_units_and_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["walk", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for title in SECTIONS.values():
        assert title + ":" in text
    assert ("--stroke-mm X stroke: the foot's travel in support; in (0, 1000] [mm]; default 60 on the built-ins, "
            "scaled to the robot's leg length (Froude)") in text
    assert "--beta X support factor" in text and "default the gait's" in text


def test_typed_flags_only_override_the_file(tmp_path, capsys):
    a = tmp_path / "a"
    assert main(["walk", "--stroke-mm", "50", "--pi-gains", "0.1,0.2", "--duration", "1", "--quiet",
                 "--out", str(a)]) == 0
    b = tmp_path / "b"
    assert main(["walk", "--config", str(a / "metrics.json"), "--pi-gains", "0.3,0.4", "--quiet",
                 "--out", str(b)]) == 0
    c = json.loads((b / "metrics.json").read_text())["config"]
    assert c["spatial"]["stroke_mm"] == 50.0 and c["run"]["duration_s"] == 1.0        # from the file
    assert (c["stability"]["pi_kp"], c["stability"]["pi_ki"]) == (0.3, 0.4)           # typed
    # "default" gives an optional value back to the run
    d = tmp_path / "d"
    assert main(["walk", "--config", str(a / "metrics.json"), "--gait", "trot", "--beta", "default", "--quiet",
                 "--out", str(d)]) == 0
    assert json.loads((d / "metrics.json").read_text())["beta"] == 0.5
    # a bad value in the file is named by its field, a typed one by its flag; nothing is written
    bad = tmp_path / "bad.toml"
    bad.write_text("[run]\nduration_s = -1\n")
    assert main(["walk", "--config", str(bad), "--quiet", "--out", str(tmp_path / "n1")]) == 2
    assert main(["walk", "--config", str(bad), "--duration", "-2", "--quiet", "--out", str(tmp_path / "n2")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].endswith(f"{bad} [run] duration_s = -1: out of range; must be > 0 [s]")
    assert err[1].endswith("--duration -2: out of range; must be > 0 [s]")
    assert not (tmp_path / "n1").exists() and not (tmp_path / "n2").exists()


def _same_metrics(a: dict, b: dict) -> None:
    volatile = {"wall_time_s", "video_render_fps", "max_lateness_ms", "deadline_misses"}
    for k in set(a) | set(b):
        if k in volatile:
            continue
        x, y = a.get(k), b.get(k)
        if isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), k
        else:
            assert x == y, k


def test_config_from_metrics_json_reruns_the_walk_exactly(tmp_path):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    assert main(["walk", "--robot", "hexapod", "--pcrg", "ac", "--df-mm", "5,-2", "--duration", "2", "--quiet",
                 "--out", str(a)]) == 0
    ma = json.loads((a / "metrics.json").read_text())
    assert ma["config"]["gait"]["beta"] == 0.85    # resolved, not null
    assert main(["walk", "--config", str(a / "metrics.json"), "--quiet", "--out", str(b)]) == 0
    mb = json.loads((b / "metrics.json").read_text())
    _same_metrics(ma, mb)
    assert (a / "trace.csv").read_bytes() == (b / "trace.csv").read_bytes()
    assert main(["walk", "--config", str(a / "metrics.json"), "--beta", "0.8", "--quiet", "--out", str(c)]) == 0
    mc = json.loads((c / "metrics.json").read_text())
    assert mc["beta"] == 0.8 and mc["config"]["gait"]["beta"] == 0.8
    assert mc["config"]["stability"]["pcrg"] == "ac" and mc["ssm_mean_mm"] != ma["ssm_mean_mm"]


@pytest.mark.physics
def test_config_from_metrics_json_reruns_a_mujoco_walk_exactly(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["walk", "--backend", "mujoco", "--robot", "hexapod", "--terrain", "uneven", "--pcrg", "bfp",
                 "--duration", "0.6", "--quiet", "--out", str(a)]) == 0
    ma = json.loads((a / "metrics.json").read_text())
    assert ma["config"]["terrain"]["terrain_seed"] == 0 and ma["config"]["run"]["timestep_s"] == 0.002
    assert main(["walk", "--config", str(a / "metrics.json"), "--quiet", "--out", str(b)]) == 0
    _same_metrics(ma, json.loads((b / "metrics.json").read_text()))
    assert (a / "trace.csv").read_bytes() == (b / "trace.csv").read_bytes()
