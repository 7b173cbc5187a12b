"""The shell examples of the README and the user guide run and exit with status 0.

The user guide marks what is tested: a fenced block whose info string is
``text file=NAME`` is written to ``NAME`` in a temporary folder, and every line of
a ``sh test`` block is run there (in order, through ``sh``), with ``examples/``
linked into the folder and the ``hmlv`` of this interpreter first on ``PATH``.
From the README, the Alchemy command lines of "Markov logic, as in Alchemy" are
run on a small Friends-and-Smokers program written as ``prog.mln`` / ``ev.db`` /
``train.db``, and the quick-start ``hmlv detect`` line.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
GUIDE = REPO / "docs" / "user-guide.md"
README = REPO / "README.md"
FENCE = re.compile(r"^```([^\n]*)\n(.*?)^```", re.M | re.S)


def _blocks(text: str) -> list[tuple[str, str]]:
    return [(m.group(1).strip(), m.group(2)) for m in FENCE.finditer(text)]


def _commands(body: str) -> list[str]:
    joined = body.replace("\\\n", " ")
    return [line.strip() for line in joined.splitlines()
            if line.strip() and not line.strip().startswith("#")]


def _environment() -> dict:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def _workspace(tmp_path: Path) -> Path:
    (tmp_path / "examples").symlink_to(REPO / "examples", target_is_directory=True)
    return tmp_path


def _run(command: str, cwd: Path) -> subprocess.CompletedProcess:
    done = subprocess.run(command, shell=True, cwd=cwd, env=_environment(),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"{command}\nexit {done.returncode}\n{done.stderr[-2000:]}"
    return done


def test_guide_marks_files_and_commands():
    kinds = [info for info, _ in _blocks(GUIDE.read_text())]
    assert sum(info == "sh test" for info in kinds) >= 8
    files = [info.split("=", 1)[1] for info in kinds if info.startswith("text file=")]
    assert {"smokers.mln", "smokers.db", "circles/manifest.json"} <= set(files)


def test_user_guide_commands(tmp_path):
    work = _workspace(tmp_path)
    outputs = {}
    for info, body in _blocks(GUIDE.read_text()):
        if info.startswith("text file="):
            target = work / info.split("=", 1)[1]
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(body)
        elif info == "sh test":
            for command in _commands(body):
                outputs[command] = _run(command, work)
    # a few of the numbers the guide quotes
    exact = dict(line.split() for line in (work / "exact.result").read_text().splitlines())
    assert exact["Cancer(Anna)"] == "0.817574" and exact["Smokes(Bob)"] == "0.590445"
    assert (work / "map.result").read_text().split() == [
        "Smokes(Bob)", "Smokes(Chris)", "Cancer(Anna)", "Cancer(Bob)", "Cancer(Chris)"]
    # the kept layer re-run by hand gives the runner's marginals (two squares: >= 2 atoms)
    kept = dict(line.split() for line in
                (work / "kept" / "synth_0002-pass0-layer2.runner.result").read_text().splitlines())
    rerun = dict(line.split() for line in (work / "layer2.result").read_text().splitlines())
    squares = [atom for atom in kept if atom.startswith("square(")]
    assert len(squares) >= 2
    for atom in squares:
        assert float(rerun[atom]) == pytest.approx(float(kept[atom]), abs=1e-6), atom
        assert float(kept[atom]) > 0.5
    circles = (work / "circles.json").read_text()
    assert circles.count('"circle"') == 3 and "0.880797" in circles


def _readme_commands() -> list[str]:
    text = README.read_text()
    section = text.split("## Markov logic, as in Alchemy", 1)[1].split("\n## ", 1)[0]
    lines = [re.sub(r"\s+#.*$", "", line.strip()) for line in section.splitlines()
             if line.startswith("    hmlv ")]
    start = re.search(r"&& (hmlv detect [^\n]*)", text)
    return lines + ([start.group(1)] if start else [])


README_PROGRAM = """\
person = {Anna, Bob, Chris}
Smokes(person)
Cancer(person)
Friends(person, person)
1.5 Smokes(x) => Cancer(x)
1.1 Friends(x, y) => (Smokes(x) <=> Smokes(y))
"""


def test_readme_commands(tmp_path):
    commands = _readme_commands()
    assert len(commands) >= 8 and any("-bp" in c for c in commands)
    work = _workspace(tmp_path)
    (work / "prog.mln").write_text(README_PROGRAM)
    (work / "ev.db").write_text("Smokes(Anna)\nFriends(Anna, Bob)\nFriends(Bob, Anna)\n")
    (work / "train.db").write_text("Smokes(Anna)\nCancer(Anna)\nFriends(Anna, Bob)\n"
                                   "Friends(Bob, Anna)\nSmokes(Bob)\n")
    for command in commands:
        if command.startswith("hmlv detect") and "out/" in command:
            (work / "out").mkdir(exist_ok=True)
        _run(command, work)
    assert (work / "net.uai").read_text().startswith("MARKOV")
    assert "Smokes(x) => Cancer(x)" in (work / "learned.mln").read_text()


@pytest.mark.parametrize("bad, message", [
    ("1.5 Smoke(x) => Cancer(x)\n", "unknown predicate 'Smoke' (did you mean 'Smokes'?)"),
])
def test_guide_error_example(tmp_path, bad, message):
    """The error display quoted in the guide: location, message, caret, exit status 2."""
    (tmp_path / "bad.mln").write_text(README_PROGRAM.replace("1.5 Smokes(x) => Cancer(x)\n", bad))
    (tmp_path / "ev.db").write_text("Smokes(Anna)\n")
    done = subprocess.run("hmlv infer -i bad.mln -e ev.db -r o.result -q Cancer", shell=True,
                          cwd=tmp_path, env=_environment(), capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2
    lines = done.stderr.splitlines()
    assert lines[0] == f"bad.mln:5:5: error: {message}"
    assert lines[1].strip() == bad.strip() and lines[2].strip() == "^~~~~"
    assert "Traceback" not in done.stderr and not (tmp_path / "o.result").exists()


def test_doc_pictures_exist_and_are_small():
    images = REPO / "docs" / "images"
    referenced = set()
    for doc in (REPO / "docs").glob("*.md"):
        referenced.update(re.findall(r"!\[[^\]]*\]\(images/([^)]+)\)", doc.read_text()))
    assert len(referenced) >= 2
    for name in referenced:
        data = (images / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", name
    assert sum(p.stat().st_size for p in images.iterdir()) < 600_000
