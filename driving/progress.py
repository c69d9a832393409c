"""Progress of a long loop: a tqdm bar on a terminal, plain periodic lines anywhere else.

A tqdm bar written into a log file (nohup, SLURM, a pipe) becomes megabytes of carriage-return
lines; where stderr is no terminal, `bar` returns a `PlainProgress` that logs one line at most
every `every_s` seconds instead ("collect: 4000/20000 frames (20 %), 61.3 frame/s, 4.3 min
left"), and one at the end.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Iterable, Iterator
from typing import Any

log = logging.getLogger("progress")


def on_terminal() -> bool:
    return bool(getattr(sys.stderr, "isatty", lambda: False)())


class PlainProgress:
    """The part of tqdm's interface the project's loops use, as periodic log lines."""

    def __init__(self, iterable: Iterable | None = None, total: int | None = None,
                 initial: int = 0, desc: str | None = None, unit: str = "it",
                 every_s: float = 60.0, **_: Any):
        self.iterable = iterable
        if total is None and iterable is not None and hasattr(iterable, "__len__"):
            total = len(iterable)  # type: ignore[arg-type]
        self.total, self.n, self.start_n = total, int(initial), int(initial)
        self.desc, self.unit, self.every_s = desc or "progress", unit, float(every_s)
        self.t0 = self.last = time.monotonic()
        self.postfix = ""

    def __iter__(self) -> Iterator:
        for item in self.iterable or ():
            yield item
            self.update(1)

    def __enter__(self) -> PlainProgress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def update(self, n: int = 1) -> None:
        self.n += int(n)
        now = time.monotonic()
        if now - self.last >= self.every_s:
            self.last = now
            log.info("%s", self.line())

    def set_postfix(self, ordered_dict: dict | None = None, refresh: bool = True, **kw: Any) -> None:
        items = {**(ordered_dict or {}), **kw}
        self.postfix = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                                 for k, v in items.items())

    def set_description(self, desc: str | None = None, refresh: bool = True) -> None:
        self.desc = desc or self.desc

    def refresh(self) -> None:
        pass

    def line(self) -> str:
        elapsed = max(time.monotonic() - self.t0, 1e-9)
        rate = (self.n - self.start_n) / elapsed
        parts = [f"{self.desc}: {self.n}"]
        if self.total:
            parts[0] += f"/{self.total} {self.unit} ({100 * self.n / self.total:.0f} %)"
        else:
            parts[0] += f" {self.unit}"
        parts.append(f"{rate:.3g} {self.unit}/s")
        if self.total and rate > 0 and self.n < self.total:
            parts.append(f"{(self.total - self.n) / rate / 60:.1f} min left")
        if self.postfix:
            parts.append(self.postfix)
        return ", ".join(parts)

    def close(self) -> None:
        if self.n > self.start_n:
            log.info("%s (done)", self.line())
            self.start_n = self.n  # a second close logs nothing


def bar(iterable: Iterable | None = None, *, disable: bool = False, **kwargs: Any):
    """tqdm(iterable, **kwargs) on a terminal; PlainProgress where stderr is a file or pipe;
    nothing at all with disable=True."""
    if disable:
        return _Silent(iterable, **kwargs)
    if not on_terminal():
        return PlainProgress(iterable, **kwargs)
    from tqdm import tqdm

    return tqdm(iterable, **kwargs)


class _Silent(PlainProgress):
    def update(self, n: int = 1) -> None:
        self.n += int(n)

    def close(self) -> None:
        pass
