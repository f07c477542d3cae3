"""Run every benchmark module in this package (``make bench``)."""
import importlib
import pkgutil
from pathlib import Path

for info in sorted(pkgutil.iter_modules([str(Path(__file__).parent)]), key=lambda m: m.name):
    if not info.name.startswith("_"):
        print(f"== bench.{info.name}")
        importlib.import_module(f"bench.{info.name}").main()
