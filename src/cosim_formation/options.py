"""Command-line option types that validate numbers before any arithmetic.

Each factory returns an argparse ``type=`` callable that refuses NaN, infinity and values
outside a stated range with a message naming the range (argparse then names the option
and exits with status 2).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from pathlib import Path


def number(low: float, high: float, *, low_open: bool = False) -> Callable[[str], float]:
    """A finite float in [low, high] (or (low, high] with ``low_open``)."""
    bracket = "(" if low_open else "["

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, found {text!r}") from None
        below = value <= low if low_open else value < low
        if not math.isfinite(value) or below or value > high:
            raise argparse.ArgumentTypeError(
                f"expected a finite number in {bracket}{low:g}, {high:g}], found {text}")
        return value

    return parse


def whole(low: int, high: int) -> Callable[[str], int]:
    """A whole number in [low, high]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected a whole number, found {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"expected a whole number in [{low}, {high}], found {text}")
        return value

    return parse


def show_progress(*, no_progress: bool) -> bool:
    """Whether a command draws its progress bar: asked for, and stderr is a terminal.

    A bar written to a file or a pipe is a line of carriage returns in a log, so it is
    drawn only for a person watching.
    """
    if no_progress:
        return False
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):  # replaced or closed stderr
        return False


def add_fmu_dir(parser: argparse.ArgumentParser) -> None:
    """Add ``--fmu-dir``, the folders a command searches for plant FMUs by file name.

    Repeatable; without it the command searches ``./fmus`` and, in a clone, its ``fmus/``
    (:func:`cosim_formation.resources.default_fmu_dirs`).
    """
    parser.add_argument("--fmu-dir", type=Path, action="append", default=None,
                        help="folder to search for plant FMUs (repeatable; default: ./fmus "
                             "and, in a clone, its fmus/)")
