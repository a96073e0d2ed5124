"""numba kernels cached on disk under a key of every kernel's source.

numba stamps a cached function with the content of its own file alone. A kernel that
calls or inlines one from another file (the batch's step takes the dynamics, the servo
bank and the gait law from three others) keeps its machine code when only that other
file changes, and goes on running the old equations: after an edit or an upgrade, a
batch, a node and a benchmark would each run what the source no longer says. Every
kernel of shark_sim is therefore cached in a folder named after a hash of all the
sources its kernels are built from (shark_sim's kernel modules and shark_control's gait
law); a change to any of them starts a new folder, which fills as the kernels compile.

The folder is ``__pycache__/numba-<key>`` beside this module where that is writable,
else under the user's cache (``$XDG_CACHE_HOME`` or ``~/.cache``), and under
``NUMBA_CACHE_DIR`` when that is set.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.util
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import numba

Function = TypeVar('Function', bound=Callable[..., Any])

_PACKAGE = Path(__file__).resolve().parent
_MARK = 'cached_njit('  # the decorator's call: the modules holding kernels name it
_OTHER_SOURCES = ('shark_control.gait',)  # kernels of other packages that shark_sim's call or inline
# numba fills its configuration from the environment at run time, so no type checker sees CACHE_DIR on it.
_config: Any = numba.config


def _kernel_sources() -> list[Path]:
    """Every source file whose code goes into a shark_sim kernel, in a fixed order."""
    own = [path for path in sorted(_PACKAGE.rglob('*.py'))
           if '__pycache__' not in path.parts and _MARK in path.read_text(encoding='utf-8')]
    others = []
    for name in _OTHER_SOURCES:
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            msg = f'{name}: not importable, and shark_sim kernels are built from it'
            raise ImportError(msg)
        others.append(Path(spec.origin))
    return own + others


@functools.cache
def source_key() -> str:
    """Hex digest (16 characters) of every kernel source's path inside its package and content."""
    digest = hashlib.sha256()
    for path in _kernel_sources():
        digest.update(f'{path.parent.name}/{path.name}\0'.encode())
        digest.update(path.read_bytes())
        digest.update(b'\0')
    return digest.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK)


@functools.cache
def cache_folder() -> Path | None:
    """The folder the kernels of these sources are cached in; None where no folder can be written."""
    name = f'numba-{source_key()}'
    if _config.CACHE_DIR:
        candidates = [Path(_config.CACHE_DIR) / f'shark_sim-{name}']
    else:
        user = Path(os.environ.get('XDG_CACHE_HOME') or Path.home() / '.cache')
        candidates = [_PACKAGE / '__pycache__' / name, user / 'shark_sim' / name]
    return next((folder for folder in candidates if _writable(folder)), None)


@contextlib.contextmanager
def _numba_cache_dir(folder: Path) -> Iterator[None]:
    """numba reads its cache folder when a function's cache is set up; only ours are set up inside the block."""
    previous = _config.CACHE_DIR
    _config.CACHE_DIR = str(folder)
    try:
        yield
    finally:
        _config.CACHE_DIR = previous


def cached_njit(**options: Any) -> Callable[[Function], Function]:
    """``numba.njit(cache=True, **options)`` with the cache in :func:`cache_folder`.

    Where no folder can be written the kernels compile in every process, uncached, as
    numba does for a file it cannot cache. With ``NUMBA_DISABLE_JIT=1`` the function
    stays plain Python.
    """
    def decorate(function: Function) -> Function:
        dispatcher = numba.njit(**options)(function)
        folder = cache_folder()
        if folder is not None and hasattr(dispatcher, 'enable_caching'):
            with _numba_cache_dir(folder):
                dispatcher.enable_caching()
        return dispatcher  # type: ignore[no-any-return]

    return decorate
