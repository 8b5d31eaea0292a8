"""A one-line progress bar on a terminal; nothing when the output is piped."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import TextIO


def progress_bar(stream: TextIO = sys.stderr) -> Callable[[int, int, str], None] | None:
    """``show(done, total, text)`` redrawing one line on ``stream`` if it is a terminal, else None."""
    if not stream.isatty():
        return None

    def show(done: int, total: int, text: str) -> None:
        bar = "#" * round(20 * done / total)
        stream.write(f"\r[{bar:<20}] {done}/{total} {text}\033[K")
        if done == total:
            stream.write("\n")
        stream.flush()

    return show
