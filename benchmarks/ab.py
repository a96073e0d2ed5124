"""What the A/B benchmarks share: two checkouts, compared in alternated runs."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

PACKAGES = ('shark_sim', 'shark_backend', 'shark_description', 'shark_control', 'shark_types', 'shark_bag')


def pythonpath(checkout: Path) -> str:
    """A PYTHONPATH that imports ``checkout``'s packages (its ``src/<pkg>``) before any installed ones."""
    return os.pathsep.join(str(checkout / 'src' / package) for package in PACKAGES)


def checkouts_parser(doc: str, runs: int, after: str = 'the checkout to compare with it') -> argparse.ArgumentParser:
    """A parser taking the baseline checkout, the one compared with it, and ``--runs`` (``runs`` by default)."""
    parser = argparse.ArgumentParser(description=doc.split('\n', maxsplit=1)[0])
    parser.add_argument('before', type=Path, help='the baseline checkout')
    parser.add_argument('after', type=Path, help=after)
    parser.add_argument('--runs', type=int, default=runs, help='runs of each, alternated')
    return parser
