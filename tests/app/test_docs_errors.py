"""docs/errors.md stays true: every documented message of a scene-file or ``--set`` mistake is what
the command prints today (run in-process from the repository root, before any computation)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from laserdrop import backend
from laserdrop.app import cli

ROOT = Path(__file__).resolve().parents[2]
ROW = re.compile(r"^\| (?P<what>[^|]+) \| `(?P<cmd>[^`]+)` \| `(?P<msg>[^`]+)` \| (?P<code>\d+) \|$")


def _rows():
    for line in (ROOT / "docs" / "errors.md").read_text(encoding="utf-8").splitlines():
        m = ROW.match(line.replace("\\|", "\u2502"))
        if not m:
            continue
        cmd = m["cmd"].replace("\u2502", "|")
        needs_files = any(w in cmd for w in ("--out", "--resume", "cuda", "<")) or "run directory" in m["msg"]
        bundled = re.fullmatch(r"laserdrop (run|sweep) [A-Za-z_]+", cmd)  # a name, looked up among scenes/
        if not (cmd.startswith("laserdrop run scenes/") or bundled) or needs_files:
            continue  # the ones that need files, runs or devices are covered by tests/app/test_cli.py
        yield pytest.param(cmd, m["msg"].replace("\u2502", "|"), int(m["code"]), id=m["what"].strip())


@pytest.mark.parametrize("cmd,msg,code", list(_rows()))
def test_documented_message_is_printed(cmd, msg, code, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(backend, "init", lambda *a, **k: pytest.fail("the error must come before any computation"))
    rc = cli.main(shlex.split(cmd)[1:])
    err = capsys.readouterr().err.strip()
    assert rc == code
    assert err.replace(str(ROOT), "<repo>") == msg


def test_the_doc_has_such_rows():
    assert len(list(_rows())) >= 20
