"""Numeric CSV tables with named columns, validated cell by cell."""
from __future__ import annotations

import csv
import math
import sys
from typing import Sequence, TextIO

import numpy as np


class TableError(ValueError):
    """A CSV table is malformed; the message names the row and column."""


def read_columns(stream: TextIO, columns: Sequence[str], source: str = "input") -> np.ndarray:
    """Read the named columns of a CSV with a header into an (N, len(columns)) array.

    Rows are numbered as in the file (header = row 1). Every cell must be a
    finite number.
    """
    try:
        return _read(csv.reader(stream), columns, source)
    except (UnicodeDecodeError, csv.Error) as exc:
        raise TableError(f"{source}: not a text CSV file ({exc})") from None


def _read(reader, columns: Sequence[str], source: str) -> np.ndarray:
    header = next(reader, None)
    if header is None:
        raise TableError(f"{source}: empty file, expected a header with columns {','.join(columns)}")
    header = [h.strip() for h in header]
    missing = [c for c in columns if c not in header]
    if missing:
        raise TableError(f"{source}: missing column '{missing[0]}' (header has: {','.join(header)}; "
                         f"needs: {','.join(columns)})")
    index = [header.index(c) for c in columns]
    rows = []
    for rowno, row in enumerate(reader, start=2):
        if not row or all(not cell.strip() for cell in row):
            continue
        values = []
        for col, i in zip(columns, index):
            if i >= len(row):
                raise TableError(f"{source}: row {rowno}, column '{col}': missing value")
            cell = row[i].strip()
            try:
                value = float(cell)
            except ValueError:
                raise TableError(f"{source}: row {rowno}, column '{col}': '{cell}' is not a number") from None
            if not math.isfinite(value):
                raise TableError(f"{source}: row {rowno}, column '{col}': '{cell}' is not finite")
            values.append(value)
        rows.append(values)
    if not rows:
        raise TableError(f"{source}: no data rows")
    return np.array(rows, dtype=float)


def write_columns(stream: TextIO, columns: Sequence[str], data: np.ndarray) -> None:
    """Write an (N, len(columns)) array as CSV with a header, full precision."""
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(columns)
    for row in np.atleast_2d(data):
        writer.writerow([repr(float(x)) for x in row])



def read_table(path: str, columns: Sequence[str]) -> np.ndarray:
    """:func:`read_columns` of the file at ``path``, or of stdin when ``path`` is '-'."""
    if path == "-":
        return read_columns(sys.stdin, columns, "stdin")
    try:
        with open(path, newline="") as f:
            return read_columns(f, columns, path)
    except OSError as exc:
        raise TableError(f"cannot read {path}: {exc.strerror}") from exc
