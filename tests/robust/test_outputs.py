"""Outputs: a folder or a failed write is exit status 2 with a message; old files survive."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from hmlv.cli import handle_errors, main

PROGRAM = "person = {A, B}\nSmokes(person)\nCancer(person)\n1.5 Smokes(x) => Cancer(x)\n"
EVIDENCE = "Smokes(A)\n"


@pytest.fixture
def case(tmp_path):
    (tmp_path / "p.mln").write_text(PROGRAM)
    (tmp_path / "e.db").write_text(EVIDENCE)
    (tmp_path / "folder").mkdir()
    return tmp_path


def _invoke(case: Path, args: list[str]):
    old = os.getcwd()
    os.chdir(case)
    try:
        return CliRunner().invoke(main, args)
    finally:
        os.chdir(old)


@pytest.mark.parametrize("args,what", [
    (["infer", "-i", "p.mln", "-e", "e.db", "-r", "folder", "-q", "Cancer", "-exact"],
     "result file 'folder': it is a folder"),
    (["learnwts", "-i", "p.mln", "-o", "folder", "-t", "e.db", "-g", "--quiet"],
     "output file 'folder': it is a folder"),
    (["ground", "p.mln", "-e", "e.db", "-q", "Cancer", "--uai", "folder"],
     "UAI file 'folder': it is a folder"),
])
def test_output_that_is_a_folder_is_a_clear_error(case, args, what):
    result = _invoke(case, args)
    assert result.exit_code == 2, result.output
    assert what in result.output
    assert "Traceback" not in result.output
    assert list((case / "folder").iterdir()) == []


def _limit_file_size():
    resource.setrlimit(resource.RLIMIT_FSIZE, (0, 0))


@pytest.mark.parametrize("flags,target", [
    (["infer", "-i", "p.mln", "-e", "e.db", "-r", "out.result", "-q", "Cancer", "-exact"],
     "out.result"),
    (["learnwts", "-i", "p.mln", "-o", "out.mln", "-t", "e.db", "-g", "--quiet"], "out.mln"),
])
def test_failed_write_keeps_the_old_file(case, flags, target):
    (case / target).write_text("old\n")
    done = subprocess.run([sys.executable, "-m", "hmlv.cli", *flags], cwd=case,
                          capture_output=True, text=True, preexec_fn=_limit_file_size,
                          check=False)
    assert done.returncode == 2, done.stderr
    assert "cannot write" in done.stderr and "file too large" in done.stderr
    assert "Traceback" not in done.stderr
    assert (case / target).read_text() == "old\n"
    assert sorted(p.name for p in case.iterdir()) == sorted(
        ["p.mln", "e.db", "folder", target])  # no temporary file left behind


def test_os_error_is_located_exit_2(capsys):
    @handle_errors
    def body():
        raise PermissionError(13, "Permission denied", "locked.db")

    with pytest.raises(SystemExit) as info:
        body()
    assert info.value.code == 2
    assert capsys.readouterr().err.strip() == "locked.db: error: Permission denied"


def test_interrupt_is_exit_130_without_traceback(capsys):
    @handle_errors
    def body():
        raise KeyboardInterrupt

    with pytest.raises(SystemExit) as info:
        body()
    assert info.value.code == 130
    assert capsys.readouterr().err.strip() == "interrupted"


def test_interrupt_while_dispatching_is_exit_130(monkeypatch):
    import click

    def interrupted(self, ctx):
        raise KeyboardInterrupt

    monkeypatch.setattr(click.Command, "invoke", interrupted)
    result = CliRunner().invoke(main, ["check", "x.mln"])
    assert result.exit_code == 130
    assert "interrupted" in result.output and "Traceback" not in result.output


def test_mem_limit_is_in_the_help():
    result = CliRunner().invoke(main, ["infer", "--help"])
    assert "-memLimit" in result.output
