"""The manual's examples run: every ```python block of docs/*.md and README.md is executed,
and every `dd2lm ...` line of a ```sh block parses with today's command line."""
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]


def blocks(language: str):
    """(page:line, text) of every fenced block in ``language``."""
    for page in PAGES:
        text = page.read_text()
        for m in re.finditer(rf"```{language}\n(.*?)```", text, re.S):
            yield f"{page.name}:{text[:m.start()].count(chr(10)) + 1}", m.group(1)


def dd2lm_lines():
    """Every `dd2lm ...` command of the sh blocks, continuation lines joined, comments cut."""
    for where, text in blocks("sh"):
        for line in re.sub(r"\\\n\s*", " ", text).splitlines():
            line = line.split(" #")[0].strip()
            if line.startswith("dd2lm "):
                yield where, line


PYTHON = list(blocks("python"))
COMMANDS = list(dd2lm_lines())


def test_the_manual_has_examples():
    assert len(PYTHON) >= 3 and len(COMMANDS) >= 20


@pytest.mark.parametrize("where, code", PYTHON, ids=[w for w, _ in PYTHON])
def test_python_example_runs(where, code, tmp_path):
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300, env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, f"{where}:\n{code}\n{proc.stderr[-2000:]}"


@pytest.mark.parametrize("where, line", COMMANDS, ids=[f"{w} {c[:40]}" for w, c in COMMANDS])
def test_command_example_parses(where, line):
    from dd2lm.cli.main import build_parser
    words = shlex.split(line.split("|")[0].split(">")[0])[1:]
    try:
        build_parser().parse_args(words)
    except SystemExit as exc:
        pytest.fail(f"{where}: `{line}` does not parse (exit {exc.code})")
