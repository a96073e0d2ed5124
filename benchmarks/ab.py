"""What the A/B benchmarks share: two checkouts, compared in alternated runs."""

from __future__ import annotations

import argparse
from pathlib import Path


def checkouts_parser(doc: str, runs: int, after: str = 'the checkout to compare with it') -> argparse.ArgumentParser:
    """A parser taking the baseline checkout, the one compared with it, and ``--runs`` (``runs`` by default)."""
    parser = argparse.ArgumentParser(description=doc.split('\n', maxsplit=1)[0])
    parser.add_argument('before', type=Path, help='the baseline checkout')
    parser.add_argument('after', type=Path, help=after)
    parser.add_argument('--runs', type=int, default=runs, help='runs of each, alternated')
    return parser
