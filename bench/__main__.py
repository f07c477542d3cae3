"""Run every benchmark module in this package (``make bench``), except the
10-minute soak (run it alone: ``python -m bench.soak``)."""
import importlib
import pkgutil
from pathlib import Path

LONG_RUNNING = {"soak"}

for info in sorted(pkgutil.iter_modules([str(Path(__file__).parent)]), key=lambda m: m.name):
    if not info.name.startswith("_") and info.name not in LONG_RUNNING:
        print(f"== bench.{info.name}")
        importlib.import_module(f"bench.{info.name}").main()
