"""The command line's conventions: version, help on every option, the keys table, the outline
picture, a run's warnings as lines, a resumed sweep saying what it skipped, plan.json."""

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from reduced_model import __version__
from reduced_model.io.case import DEFAULTS, SCHEMA, key_table
from reduced_model.cli import build_parser, main

BASELINE = Path(__file__).resolve().parents[1] / "cases" / "paper" / "baseline.yaml"


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"reduced-model {__version__}"


def _actions(parser):
    for action in parser._actions:
        if action.choices and hasattr(action.choices, "items"):
            for name, sub in action.choices.items():
                yield from ((name, a) for a in sub._actions)
        else:
            yield "", action


def test_every_option_of_every_command_has_help_text():
    missing = [f"{command} {action.dest}" for command, action in _actions(build_parser())
               if not action.help and action.dest != "command"]
    assert not missing, missing


def test_the_description_is_whole(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    assert "Payan, Pelorson & Perrier" in text and "examples:" in text


def _leaves(schema, prefix=""):
    for name, child in schema.get("properties", {}).items():
        key = f"{prefix}{name}"
        if "properties" in child:
            yield from _leaves(child, key + ".")
        else:
            yield key


def test_every_schema_key_is_in_the_keys_table_with_a_meaning():
    table = {r["key"]: r for r in key_table()}
    assert set(_leaves(SCHEMA)) == set(table)
    assert all(r["meaning"] for r in table.values()), [k for k, r in table.items()
                                                       if not r["meaning"]]


def test_the_keys_table_shows_the_production_defaults():
    table = {r["key"]: r for r in key_table()}
    assert table["velum.youngs_modulus_pa"]["default"] == DEFAULTS["velum"]["youngs_modulus_pa"]
    assert table["flow.separation_ratio"]["default"] == DEFAULTS["flow"]["separation_ratio"]
    assert table["flow.separation_ratio"]["allowed"] == "a number in [1, 5]"


def test_keys_prints_a_section_and_refuses_an_unknown_prefix(capsys):
    assert main(["keys", "drive"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"drive\.pmax_pa\s+default 800\.0; a number in \[-10000, 10000\]", out)
    assert "velum." not in out
    assert main(["keys", "nonsense"]) == 2
    assert "no case key starts with it" in capsys.readouterr().err


def test_outline_draws_the_numbered_edges(tmp_path, capsys):
    out = tmp_path / "outline.png"
    assert main(["outline", str(BASELINE), "--out", str(out)]) == 0
    # the default outline: 133 edges, the root edge clamped, the lower face the airway's
    assert re.search(r"133 edges; attached \(clamped\): 132; airway face: 0-65",
                     capsys.readouterr().out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_runs_warnings_are_printed_at_its_end(tmp_path, capsys):
    # The baseline's velum swings onto the wall: its face moves far beyond small strain's 10 %
    # of the length within the first 50 ms (docs/theory/finite-strain.md: 8.6 mm, 28 %).
    out = tmp_path / "run"
    assert main(["run", str(BASELINE), "--out", str(out), "--quiet", "--no-figures",
                 "--set", "drive.duration_s=0.05"]) == 0
    err = capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["warnings"]
    for text in summary["warnings"]:
        assert f"warning: {text}" in err


def test_the_calibrated_model_warns_once_as_a_line(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", str(BASELINE), "--out", str(out), "--quiet", "--no-figures",
                 "--set", "flow.model=calibrated"]) == 0
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "outside its data" in ln]
    assert len(lines) == 1 and lines[0].startswith("warning: ")
    assert "CalibrationRangeWarning" not in err and ".py:" not in err
    # Near dp = 0 (t = 0 and t = 0.25 s) Re falls to 1e-10: no news, left out of the range.
    low_re = float(re.search(r"at Re ([0-9.e+-]+)-", lines[0]).group(1))
    assert low_re >= 1.0


def _tiny_sweep(tmp_path):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(yaml.safe_dump({
        "name": "tiny", "base": str(BASELINE),
        "vary": {"velum.youngs_modulus_pa": [1e5, 1e6]},
        "set": {"drive.duration_s": 0.03, "velum.mesh_size_m": 0.002}}))
    return sweep


def test_plan_json_holds_the_common_overrides_not_the_last_runs(tmp_path):
    sweep = _tiny_sweep(tmp_path)
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--quiet", "--chunk", "0/2"]) == 0
    plan = json.loads((out / "plan.json").read_text())
    assert plan["overrides"] == []
    assert plan["set"] == {"drive.duration_s": 0.03, "velum.mesh_size_m": 0.002}


def test_a_resumed_sweep_says_what_it_skipped_and_rows_keep_warnings(tmp_path, capsys):
    sweep = _tiny_sweep(tmp_path)
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--quiet"]) == 0
    first = capsys.readouterr().err
    assert main(["sweep", str(sweep), "--out", str(out), "--quiet"]) == 0
    assert "2 of 2 runs already done, skipped" in capsys.readouterr().err
    with open(out / "sweep.csv") as handle:
        rows = list(csv.DictReader(handle))
    # At 100 kPa the velum swings far beyond 10 % of its length within 30 ms (the stiffness
    # sweep: 8.1 mm of 31 mm): its row carries the small-strain warning, and the sweep says how
    # many rows have one.
    assert "small-strain" in rows[0]["warnings"]
    flagged = sum(bool(r["warnings"]) for r in rows)
    assert f"{flagged} of 2 runs have warnings" in first


def test_the_vtu_names_the_tissue_and_the_airway_pressures_apart(tmp_path):
    import meshio

    out = tmp_path / "run"
    assert main(["run", str(BASELINE), "--out", str(out), "--quiet", "--no-figures",
                 "--set", "drive.duration_s=0.025"]) == 0
    body = meshio.read(out / "velum" / "velum_0001.vtu")
    assert "tissue_pressure_pa" in body.point_data and "pressure" not in body.point_data
    face = meshio.read(out / "velum" / "airway_face_0001.vtu")
    p_air = face.point_data["airway_pressure_pa"]
    # at t = 25 ms dp = 800 sin(pi/10) = 247 Pa: the airway's pressure lies between the
    # outlet's 0 and the Bernoulli suction below it, never above the inlet's 247 Pa
    assert p_air.max() <= 800 * np.sin(np.pi / 10) + 1e-6
    assert "face_net_load_pa" in face.point_data
