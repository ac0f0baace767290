"""Every command the README and the manual (docs/) show, as written: each concrete
``usv-guidance``/``usv-sitl`` command parses with the program's own parser and names input
files that exist, each synopsis (``SCENARIO.toml``, ``[--json]``) names a subcommand that
exists, each ``python tools/...`` names a tool that is there; and the README's quick
commands run and exit 0."""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from sitl_bridge.cli import create_parser as sitl_parser
from usv_guidance.cli import create_parser

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
OUTPUTS = {"--json", "--plot", "--out", "--tlog", "--out-dir", "--save", "--log", "--record", "--mcap"}   # flags naming a file to write
PLACEHOLDER = re.compile(r"^[A-Z][A-Z0-9_]*(\.[A-Za-z0-9]+)?$")


def commands() -> list[tuple[str, str]]:
    """(page, command line) for every command in a ```bash block or an inline code span."""
    out = []
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        for block in re.findall(r"```bash\n(.*?)```", text, re.S):
            for line in block.replace("\\\n", " ").splitlines():
                line = line.strip()
                if line.startswith("#"):
                    continue
                for part in line.split(" #", 1)[0].split("&&"):
                    out.append((page.name, part.strip()))
        out += [(page.name, c) for c in re.findall(r"`((?:usv-guidance|usv-sitl) [^`]*)`", text)]
    return [(p, c) for p, c in out if c.startswith(("usv-guidance", "usv-sitl", "python tools/"))]


def is_synopsis(words: list[str]) -> bool:
    """A command with placeholders, or a subcommand named alone in the text ("`usv-guidance run`")."""
    return len(words) == 1 and not words[0].startswith("-") or any(
        "[" in w or "|" in w or "..." in w or PLACEHOLDER.match(w) for w in words)


def test_there_are_commands_to_check():
    found = commands()
    assert len(found) > 20
    assert any(c.startswith("usv-guidance demo") for _, c in found)


@pytest.mark.parametrize("page,line", commands())
def test_every_command_shown_parses_and_names_files_that_exist(page, line):
    words = shlex.split(line)
    if words[0] == "python":
        assert (ROOT / words[1]).is_file(), f"{page}: {line}: no such tool"
        return
    parser = create_parser() if words[0] == "usv-guidance" else sitl_parser()
    args = words[1:]
    if is_synopsis(args):   # a synopsis: its subcommand exists
        if words[0] == "usv-guidance" and args and not args[0].startswith("-"):
            assert args[0] in parser._subparsers._group_actions[0].choices, f"{page}: {line}"
        return
    try:
        parser.parse_args(args)
    except SystemExit as exc:   # --help exits 0
        if exc.code != 0:
            pytest.fail(f"{page}: `{line}` does not parse (exit {exc.code})")
    for before, word in zip(["", *args], args):
        if before in OUTPUTS or word.startswith("-") or ":" in word:
            continue
        if "/" in word or re.search(r"\.(toml|plan|waypoints|000|txt|json|nmea)$", word):
            if word.startswith("../shared/") and not (ROOT / "../shared").exists():
                continue
            assert (ROOT / word).exists(), f"{page}: `{line}`: {word} does not exist"


QUICK = ["usv-guidance simulate mission_files/scenarios/crossing.toml --plot {tmp}/crossing.png",
         "usv-guidance mission mission_files/harbour.plan"]


@pytest.mark.slow
@pytest.mark.parametrize("line", QUICK)
def test_the_readmes_quick_commands_run(line, tmp_path):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert line.split(" {tmp}")[0].split(" --plot")[0] in readme
    words = shlex.split(line.format(tmp=tmp_path))
    out = subprocess.run([sys.executable, "-m", "usv_guidance.cli", *words[1:]], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr


def test_the_service_unit_starts_a_command_the_daemon_takes():
    """docs/companion.md: deploy/usv-guidance.service's ExecStart is a `usv-guidance run` that
    parses as written, on a serial link, signed, pinned and without --arm (the operator arms)."""
    unit = (ROOT / "deploy" / "usv-guidance.service").read_text(encoding="utf-8")
    (line,) = [x for x in unit.splitlines() if x.startswith("ExecStart=")]
    words = shlex.split(line.split("=", 1)[1])
    assert words[0].endswith("/usv-guidance") and words[1] == "run"
    args = create_parser().parse_args(words[1:])
    assert args.connect == ["/dev/ttyAMA0"] and args.baud == 921600 and args.system_id == 1
    assert args.signing_key is not None and not args.arm
    assert "KillSignal=SIGTERM" in unit and "Restart=on-failure" in unit
