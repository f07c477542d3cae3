"""Where the package's data files are: the source tree's ``config/``, or an install's.

In a checkout (and the editable venv install) the files sit next to the
packages, in ``config/``; an ament_python install (``colcon build``) puts
the modules in ``<prefix>/lib/pythonX.Y/site-packages/`` and the data in
``<prefix>/share/dd2lm/config/`` (``setup.py``'s data files).
"""
from __future__ import annotations

from pathlib import Path

_HERE = Path(__file__).resolve()


def config_dir() -> Path:
    """The directory of ``dd2lm.yaml``, ``models/``, ``stack/`` and ``foxglove/``."""
    source = _HERE.parents[1] / "config"
    if (source / "dd2lm.yaml").is_file():
        return source
    return _HERE.parents[4] / "share" / "dd2lm" / "config"  # <prefix>/lib/pythonX.Y/site-packages/dd2lm_sim
