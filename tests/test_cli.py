import json

import pytest

from usv_guidance.cli import main


def test_simulate_writes_json_and_plot(tmp_path, scenarios_dir, capsys):
    out_json, out_png = tmp_path / "r.json", tmp_path / "r.png"
    rc = main(["simulate", str(scenarios_dir / "crossing.toml"), "--json", str(out_json), "--plot", str(out_png),
               "--astar"])
    assert rc == 0
    data = json.loads(out_json.read_text())
    for key in ("scenario", "collisions", "min_separation_m", "all_reached_goal", "vessels"):
        assert key in data
    v = data["vessels"][0]
    for key in ("name", "guidance", "reached_goal", "collided", "grounded", "time_s", "path_length_m",
                "inflection_points", "min_separation_m", "cost", "encounters", "track"):
        assert key in v
    assert data["all_reached_goal"] and data["collisions"] == 0
    assert {e["type"] for e in v["encounters"]} == {"crossing-give-way"}
    assert set(v["encounters"][0]) >= {"t_s", "other", "type", "action"}
    assert len(v["track"][0]) == 5 and v["track"][0][0] == 0.0
    assert v["astar"]["path_length_m"] > 0
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = capsys.readouterr().out
    assert "crossing-give-way with USV2: alter to starboard" in text


def test_planner_override_exits_zero_even_when_stuck(scenarios_dir, tmp_path):
    out = tmp_path / "apf.json"
    assert main(["simulate", str(scenarios_dir / "local_optimum.toml"), "--planner", "apf", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert not data["all_reached_goal"]
    assert {v["guidance"] for v in data["vessels"]} == {"apf"}


def test_bad_file_is_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\nfoo = 1\n")
    assert main(["simulate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{bad}: foo: unknown key" in err


def test_bad_arguments_exit_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["simulate", "x.toml", "--planner", "rrt"])
    assert e.value.code == 2
    assert "invalid choice" in capsys.readouterr().err
