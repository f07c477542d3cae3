"""Running the ``dd2lm`` command in-process from a test, and reading its CSV output."""
import io
import sys

import numpy as np

from dd2lm.cli.main import main


def run_cli(argv, stdin, capsys, monkeypatch):
    """(exit code, stdout, stderr) of ``dd2lm ARGV`` with ``stdin`` as its standard input."""
    monkeypatch.setattr(sys, "stdin", io.StringIO(stdin))
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def csv_table(text):
    """(header names, rows as a float array) of a CSV the command printed."""
    lines = text.strip().splitlines()
    return lines[0].split(","), np.array([[float(x) for x in row.split(",")] for row in lines[1:]])
