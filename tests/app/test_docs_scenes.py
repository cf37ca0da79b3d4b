"""docs/scenes.md stays true: its list of keys is what ``laserdrop scenes --keys`` prints today (every
key of every scene, its default and its comment).  After a key changes, regenerate the list with

    python tests/app/test_docs_scenes.py
"""

from __future__ import annotations

import contextlib
import io
import sys
from pathlib import Path

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenes.md"
BEGIN, END = "<!-- begin: laserdrop scenes --keys -->", "<!-- end: laserdrop scenes --keys -->"


def keys_text() -> str:
    from laserdrop.app import cli

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert cli.main(["scenes", "--keys"]) == 0
    return buf.getvalue()


def block(text: str) -> str:
    """The generated part of the doc: the fenced output between the two markers."""
    head, rest = text.split(BEGIN, 1)
    body, _ = rest.split(END, 1)
    return body.strip().removeprefix("```text").removesuffix("```").strip("\n") + "\n"


def test_the_doc_lists_every_key_as_the_command_prints_it():
    got = block(DOC.read_text(encoding="utf-8"))
    want = keys_text()
    assert got == want, "docs/scenes.md is out of date: run `python tests/app/test_docs_scenes.py`"


def test_the_list_has_every_section():
    got = block(DOC.read_text(encoding="utf-8"))
    for key in ("eos.p_cut = ", "scheme.riemann = ", "time.cfl = ", "output.background = ", "checkpoint.keep = ",
                "tube.particles = ", "droplet.preset = ", "laser.pressure = ", "render.p_range = ",
                "implosion.resolution = "):
        assert key in got


def write() -> None:
    text = DOC.read_text(encoding="utf-8")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    DOC.write_text(f"{head}{BEGIN}\n```text\n{keys_text()}```\n{END}{tail}", encoding="utf-8")


if __name__ == "__main__":
    write()
    sys.exit(0)
