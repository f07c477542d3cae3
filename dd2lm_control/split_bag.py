"""A rosbag2 bag written in closed splits, so a recorder killed mid-run loses only the last one.

``rosbags``' MCAP writer keeps the file's summary and the bag's
``metadata.yaml`` until :meth:`close`: a process killed with SIGKILL leaves a
file without its footer and no metadata, which no reader opens. This writer
does what rosbag2's own ``--max-bag-duration`` splitting does: it writes the
bag as a sequence of MCAP files of ``split_period`` seconds each, every one
closed (summary and footer written) by its own :class:`BagWriter` before the
next starts, and after each split it rewrites the bag's ``metadata.yaml``
(atomically, by rename) to list every closed split. At any instant the bag
directory is a complete rosbag2 bag of the closed splits; a kill loses at
most the split being written (≤ ``split_period`` of data), which stays
behind as ``.open-<n>/`` for inspection.
"""
from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import yaml

from dd2lm_control.bag import NAMESPACE, BagWriter

INFO = "rosbag2_bagfile_information"
# libyaml's loader and dumper where PyYAML has them: a split's metadata is read and the bag's
# rewritten at every close, at the recorder's expense (the pure-Python pair took ~80 ms)
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


class SplitBagWriter:
    """Same interface as :class:`dd2lm_control.bag.BagWriter`: ``write``, ``write_raw``, ``close``.

    ``split_period`` [s] of wall time per split; ``clock`` returns seconds (monotonic).
    """

    def __init__(self, path: str | Path, namespace: str = NAMESPACE, split_period: float = 2.0,
                 clock=time.monotonic):
        if not split_period > 0:
            raise ValueError(f"split_period = {split_period} must be > 0 s")
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=False)
        self.namespace = namespace
        self.split_period = float(split_period)
        self.clock = clock
        self.splits = 0                 # closed splits
        self._info: dict | None = None  # merged metadata of the closed splits
        self._writer: BagWriter | None = None
        self._dir: Path | None = None
        self._opened = 0.0
        self._count = 0

    def __enter__(self) -> "SplitBagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- writing ------------------------------------------------------------------------------
    def _current(self) -> BagWriter:
        if self._writer is None:
            self._dir = self.path / f".open-{self.splits}"
            self._writer = BagWriter(self._dir, namespace=self.namespace).__enter__()
            self._opened = self.clock()
            self._count = 0
        return self._writer

    def write(self, name: str, t: float, msg, msgtype: str | None = None) -> None:
        self._current().write(name, t, msg, msgtype)
        self._count += 1
        self.roll_if_due()

    def write_raw(self, name: str, t: float, msgtype: str, data: bytes) -> None:
        self._current().write_raw(name, t, msgtype, data)
        self._count += 1
        self.roll_if_due()

    def roll_if_due(self) -> None:
        """Close the open split once it is ``split_period`` old (call it when idle too)."""
        if self._writer is not None and self.clock() - self._opened >= self.split_period:
            self._close_split()

    def close(self) -> None:
        """Close the open split; the bag is then complete."""
        if self._writer is not None:
            self._close_split()
        if self._info is None:  # nothing was ever written: still leave a valid, empty bag
            self._empty_bag()

    # --- splits and metadata ----------------------------------------------------------------
    def _close_split(self) -> None:
        writer, folder = self._writer, self._dir
        self._writer = self._dir = None
        writer.__exit__(None, None, None)
        if self._count == 0:
            shutil.rmtree(folder)
            return
        name = f"{self.path.name}_{self.splits}.mcap"
        os.replace(next(folder.glob("*.mcap")), self.path / name)
        info = _read_info(folder)
        shutil.rmtree(folder)
        for entry in info["files"]:
            entry["path"] = name
        info["relative_file_paths"] = [name]
        self._info = info if self._info is None else _merge(self._info, info)
        self.splits += 1
        self._write_metadata()

    def _write_metadata(self) -> None:
        tmp = self.path / "metadata.yaml.tmp"
        tmp.write_text(yaml.dump({INFO: self._info}, Dumper=_DUMPER, sort_keys=True))
        os.replace(tmp, self.path / "metadata.yaml")

    def _empty_bag(self) -> None:
        folder = self.path / ".empty"
        BagWriter(folder, namespace=self.namespace).__enter__().__exit__(None, None, None)
        info = _read_info(folder)
        name = f"{self.path.name}_0.mcap"
        os.replace(next(folder.glob("*.mcap")), self.path / name)
        shutil.rmtree(folder)
        info["relative_file_paths"] = [name]
        for entry in info.get("files", []):
            entry["path"] = name
        self._info = info
        self._write_metadata()


def _read_info(folder: Path) -> dict:
    """The bag information of the rosbag2 bag in ``folder`` (its metadata.yaml)."""
    return yaml.load((folder / "metadata.yaml").read_text(), Loader=_LOADER)[INFO]


def _merge(a: dict, b: dict) -> dict:
    """Metadata of two consecutive splits as one bag."""
    start = min(a["starting_time"]["nanoseconds_since_epoch"], b["starting_time"]["nanoseconds_since_epoch"])
    end = max(a["starting_time"]["nanoseconds_since_epoch"] + a["duration"]["nanoseconds"],
              b["starting_time"]["nanoseconds_since_epoch"] + b["duration"]["nanoseconds"])
    topics = {t["topic_metadata"]["name"]: dict(t) for t in a["topics_with_message_count"]}
    for t in b["topics_with_message_count"]:
        name = t["topic_metadata"]["name"]
        if name in topics:
            topics[name]["message_count"] += t["message_count"]
        else:
            topics[name] = dict(t)
    out = dict(a)
    out.update(
        starting_time={"nanoseconds_since_epoch": start}, duration={"nanoseconds": end - start},
        message_count=a["message_count"] + b["message_count"],
        relative_file_paths=a["relative_file_paths"] + b["relative_file_paths"],
        files=a["files"] + b["files"], topics_with_message_count=list(topics.values()))
    return out
