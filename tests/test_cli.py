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


def test_an_unwritable_tlog_is_one_line_exit_2(tmp_path, capsys):
    where = tmp_path / "no such folder" / "run.tlog"
    assert main(["run", "--connect", "udpin:127.0.0.1:14999", "--tlog", str(where), "--max-time-s", "0.1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{where}: --tlog: cannot write" in err


def test_the_daemon_tlog_holds_every_frame_in_and_out(tmp_path):
    """Frames of both directions, each with its time; pymavlink reads the file back."""
    from usv_guidance.link import tlog
    from usv_guidance.link.mav import encoder, mavutil

    a, b = encoder(1, 1), encoder(1, 191)
    w = tlog.TlogWriter(tmp_path / "x.tlog")
    frames = [a.heartbeat_encode(11, 3, 0, 0, 0).pack(a), b.statustext_encode(6, b"hello").pack(b),
              a.global_position_int_encode(5, 1, 2, 0, 0, 0, 0, 0, 0).pack(a)]
    for k, f in enumerate(frames):
        w.write(f, 1_700_000_000.0 + k)
    w.close()
    records = tlog.read(tmp_path / "x.tlog")
    assert [f for _, f in records] == frames and [tlog.source(f) for _, f in records] == [(1, 1), (1, 191), (1, 1)]
    assert [u for u, _ in records] == [1_700_000_000_000_000 + k * 1_000_000 for k in range(3)]
    replay = mavutil.mavlink_connection(str(tmp_path / "x.tlog"))
    kinds = []
    while (m := replay.recv_match()) is not None:
        kinds.append(m.get_type())
    assert kinds == ["HEARTBEAT", "STATUSTEXT", "GLOBAL_POSITION_INT"]


def test_a_tlog_on_a_full_disk_is_closed_with_its_path_said_and_nothing_raised():
    """Issue 31: a full disk under --tlog made the daemon exit mid-mission. The writer keeps
    the first failure ("FILE: reason"), closes the file and drops the rest, counted."""
    import os

    from usv_guidance.link import tlog
    from usv_guidance.link.mav import encoder

    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full on this system")
    a = encoder(1, 1)
    frame = a.heartbeat_encode(11, 3, 0, 0, 0).pack(a)
    w = tlog.TlogWriter("/dev/full")
    for _ in range(2000):                     # 46 kB: past any write buffer
        w.write(frame)
    w.close()
    assert w.error == "/dev/full: No space left on device"
    assert 0 < w.dropped < 2000


def test_bad_arguments_exit_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["simulate", "x.toml", "--planner", "rrt"])
    assert e.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_free_udp_ports_handed_out_are_never_the_same_twice():
    """The demo and the end-to-end tests take several ports in a row; the kernel may offer a
    closed probe's number again, and two processes then fight over one port."""
    from usv_guidance.demo import free_udp_port

    ports = [free_udp_port() for _ in range(500)]
    assert len(set(ports)) == len(ports)


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_the_daemon_stops_on_a_signal_between_two_steps_and_writes_its_report(tmp_path, sig):
    """SIGTERM (systemd's stop) and Ctrl-C's SIGINT end the loop between two steps and the report
    at stop is written; SIGTERM also when the shell started the daemon in the background with
    SIGINT ignored. Before, Python's default SIGTERM killed it with no report, and a SIGINT
    inherited as ignored left it running until killed."""
    import signal
    import socket
    import subprocess
    import sys
    import time

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    # SIGTERM: with SIGINT ignored, as for `usv-guidance run ... &`; SIGINT: as Ctrl-C at a terminal
    # (set to its default, whatever this test runner inherited)
    inherited = signal.SIG_IGN if sig == "SIGTERM" else signal.SIG_DFL
    log = tmp_path / "daemon.log"
    with open(log, "w") as out:
        p = subprocess.Popen([sys.executable, "-m", "usv_guidance.cli", "run", "--connect", f"udpin:127.0.0.1:{port}"],
                             stdout=out, stderr=subprocess.STDOUT,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, inherited))
        try:
            deadline = time.monotonic() + 30
            while "listening on" not in log.read_text() and time.monotonic() < deadline:
                time.sleep(0.05)
            assert "listening on" in log.read_text(), log.read_text()
            t0 = time.monotonic()
            p.send_signal(getattr(signal, sig))
            rc = p.wait(timeout=5)
            took = time.monotonic() - t0
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
    text = log.read_text()
    assert rc == 0 and took < 2.0, (rc, took, text)
    assert "stopped after" in text and "Traceback" not in text, text


def test_simulate_writes_compact_json_unless_asked_to_indent(tmp_path, scenarios_dir, capsys):
    """Issue 11: the result JSON is compact by default (the tracks make most of it);
    ``--json-indent N`` indents it for people; the content is the same; a bad N is one line."""
    compact, indented = tmp_path / "c.json", tmp_path / "i.json"
    assert main(["simulate", str(scenarios_dir / "crossing.toml"), "--json", str(compact)]) == 0
    assert main(["simulate", str(scenarios_dir / "crossing.toml"), "--json", str(indented), "--json-indent", "1"]) == 0
    a, b = compact.read_text(), indented.read_text()
    assert json.loads(a) == json.loads(b)
    assert "\n" not in a and len(a) < 0.8 * len(b)
    assert b.startswith('{\n "scenario"')
    capsys.readouterr()
    assert main(["simulate", str(scenarios_dir / "crossing.toml"), "--json-indent", "99"]) == 2
    assert capsys.readouterr().err.strip().endswith("--json-indent must be 0 to 16, not 99")


@pytest.mark.parametrize("where", ["after", "before"])
def test_simulate_v_says_each_encounter_and_vv_every_decision(scenarios_dir, where):
    """Issue 30: `usv-guidance simulate -v`, as the docs write it, was refused ("unrecognized
    arguments: -v"), and `-v simulate` printed the same 5 lines as without. -v, before or after
    the command, now logs each encounter as it opens and closes, in the daemon's words; -vv
    every vessel's every decision."""
    import subprocess
    import sys

    scenario = str(scenarios_dir / "head_on.toml")

    def run(*flags):
        args = ["simulate", *flags, scenario] if where == "after" else [*flags, "simulate", scenario]
        done = subprocess.run([sys.executable, "-m", "usv_guidance.cli", *args], capture_output=True, text=True,
                              timeout=300)
        assert done.returncode == 0, done.stderr
        assert done.stdout.startswith("scenario head-on: 2 vessels")
        return [line.split(": ", 1)[1] for line in done.stderr.splitlines() if " usv_guidance.sim: " in line]

    assert run() == []
    said = run("-v")
    assert [x for x in said if "head-on with" in x] == [
        "t=   0.0 s  USV1: head-on with USV2: alter to starboard; starboard 30 deg, CPA 5 m",
        "t=   0.0 s  USV2: head-on with USV1: alter to starboard; starboard 60 deg, CPA 5 m"]
    assert "t=  15.0 s  USV1: clear of USV2 (head-on)" in said
    every = run("-vv")
    steps = [x for x in every if "-> heading" in x]
    assert len(steps) >= 50 and set(said) <= set(every)     # both vessels' steps of a 30 s run, at 1 s
    assert any(x.startswith("t=   1.0 s  USV1: local (head-on with USV2: alter to starboard -> course 75 ")
               and "by rule 14 (USV2)" in x for x in steps), steps[:5]


def test_demo_with_a_scenario_the_sitl_cannot_sail_says_why_in_one_line_before_starting(tmp_path, scenarios_dir, capsys):
    """Issue 30: `demo --scenario mission_files/scenarios/head_on.toml` printed only "the SITL
    wrote no record; see .../sitl.log", the reason in the log alone. It is refused now before
    anything starts, with the reason."""
    out = tmp_path / "out"
    path = scenarios_dir / "head_on.toml"
    assert main(["demo", "--scenario", str(path), "--out-dir", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"usv-guidance: error: {path}: vessel: needs exactly one vessel with guidance = \"mavlink\" "
                   "(the boat a SITL sails), found 0"]
    assert not out.exists()                 # nothing started, nothing written


def test_counts_of_one_are_said_in_the_singular(scenarios_dir, capsys):
    """Issue 30: "1 vessels", "1 waypoints". One rule (``wording.counted``) for every count said."""
    from usv_guidance.wording import counted

    assert [counted(n, "rally point") for n in (0, 1, 2)] == ["0 rally points", "1 rally point", "2 rally points"]
    assert main(["simulate", str(scenarios_dir / "static_obstacles.toml")]) == 0
    assert capsys.readouterr().out.startswith("scenario static-obstacles: 1 vessel, ")


def test_no_help_text_stops_mid_sentence():
    """Issue 30: `evaluate --help` for --scale ended "... from the vessel at each". No option's
    help, in any command of either program, ends on a word a sentence cannot end on."""
    import argparse

    from sitl_bridge.cli import create_parser as sitl_parser
    from usv_guidance.cli import create_parser

    dangling = {"a", "an", "the", "of", "at", "each", "and", "or", "with", "for", "by", "from", "its",
                "is", "as", "every"}
    parsers = [create_parser(), sitl_parser()]
    for p in list(parsers):
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                parsers += list(action.choices.values())
    cut = [(p.prog, a.option_strings or a.dest, a.help) for p in parsers for a in p._actions
           if a.help and a.help != argparse.SUPPRESS and a.help.rstrip(" .)").split()[-1].lower() in dangling]
    assert len(parsers) >= 9 and cut == []
