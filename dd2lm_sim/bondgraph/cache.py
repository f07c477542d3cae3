"""Cache of generated Python modules, so a node starts without running sympy.

An entry is keyed by a hash of the model file's bytes, the form's name, an
optional variant string and the bond-graph package's own source (so editing
the engine or the code generator invalidates every entry). The directory is
``$DD2LM_CACHE_DIR``, else ``$XDG_CACHE_HOME/dd2lm``, else ``~/.cache/dd2lm``.
A hit only reads, compiles and executes the stored file; sympy is imported
only on a miss. Corrupt, truncated or stale entries are regenerated; files
are written atomically, so nodes starting together never see half a file.

This module imports nothing heavy: keep it that way.
"""
from __future__ import annotations

import hashlib
import os
import re
import tempfile
import types
import warnings
from functools import lru_cache
from pathlib import Path
from typing import Callable

ENV_VAR = "DD2LM_CACHE_DIR"
_PACKAGE_DIR = Path(__file__).resolve().parent
_END = "# end of generated module "


def cache_dir() -> Path:
    """The cache directory (not created here)."""
    if os.environ.get(ENV_VAR):
        return Path(os.environ[ENV_VAR]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "dd2lm"


@lru_cache(maxsize=1)
def generator_fingerprint() -> str:
    """Hash of every Python source file of the bond-graph package."""
    digest = hashlib.sha256()
    for path in sorted(_PACKAGE_DIR.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def cache_key(model: bytes | str, form: str, variant: str = "") -> str:
    """The key of ``form`` of the model whose file content is ``model``."""
    if isinstance(model, str):
        model = model.encode()
    digest = hashlib.sha256(b"dd2lm generated module\0")
    for part in (generator_fingerprint().encode(), model, form.encode(), variant.encode()):
        digest.update(len(part).to_bytes(8, "little") + part)
    return digest.hexdigest()[:40]


def entry_path(key: str, form: str, directory: Path | None = None) -> Path:
    """Where the entry of ``key`` lives."""
    slug = re.sub(r"[^A-Za-z0-9]+", "_", form).strip("_") or "form"
    return Path(directory or cache_dir()) / f"{slug}-{key}.py"


def cached_module(model: bytes | str, form: str, build_source: Callable[[str], str],
                  variant: str = "", directory: Path | None = None) -> types.ModuleType:
    """Load the generated module of ``form``, generating and storing it on a miss.

    ``build_source(key)`` returns the module source with ``CACHE_KEY = key``
    (normally ``codegen_python.generate_module(form_exprs, key)``); it is
    called only when no valid entry exists. If the directory cannot be
    written, the module is loaded from memory with a warning.
    """
    key = cache_key(model, form, variant)
    path = entry_path(key, form, directory)
    module = _load(path, key)
    if module is not None:
        return module
    source = build_source(key) + f"{_END}{key}\n"
    try:
        _atomic_write(path, source)
    except OSError as exc:
        warnings.warn(f"cannot write the generated-code cache {path.parent}: {exc}; "
                      f"set {ENV_VAR} to a writable directory so nodes start fast", stacklevel=2)
        return _execute(source, path, key)
    module = _load(path, key)
    if module is None:
        raise RuntimeError(f"generated module {path} does not load; this is a code-generator bug")
    return module


def _load(path: Path, key: str) -> types.ModuleType | None:
    """The module at ``path`` if it is complete and carries ``key``, else None."""
    try:
        source = path.read_text()
    except (OSError, UnicodeDecodeError):
        return None
    if not source.endswith(f"{_END}{key}\n"):
        return None
    try:
        module = _execute(source, path, key)
    except Exception:  # any failure of a cached file means: regenerate it
        return None
    if getattr(module, "CACHE_KEY", None) != key or not callable(getattr(module, "bind", None)):
        return None
    return module


def _execute(source: str, path: Path, key: str) -> types.ModuleType:
    module = types.ModuleType(f"dd2lm_generated_{key}")
    module.__file__ = str(path)
    exec(compile(source, str(path), "exec"), module.__dict__)
    return module


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
