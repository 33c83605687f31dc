"""What every performance benchmark prints and hands to ``run_all.py``: named figures, each
with its value, unit and target (a ratio measured in the same run where the target is one)."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path


@dataclass(frozen=True)
class Figure:
    """One measured figure: name (what it is), value, unit, target (as the issue states
    it, e.g. ``≥ 20``), met (whether the value meets it)."""

    name: str
    value: float
    unit: str
    target: str
    met: bool


def at_least(name: str, value: float, unit: str, target: float) -> Figure:
    return Figure(name, value, unit, f"≥ {target:g}", bool(value >= target))


def at_most(name: str, value: float, unit: str, target: float) -> Figure:
    return Figure(name, value, unit, f"≤ {target:g}", bool(value <= target))


def format_value(value: float) -> str:
    if not math.isfinite(value):
        return str(value)
    if value == 0 or 1e-3 <= abs(value) < 1e5:
        return f"{value:.3g}" if abs(value) < 100 else f"{value:.0f}"
    return f"{value:.2e}"


def report(benchmark: str, figures: list[Figure], json_path: str | None) -> int:
    """Print the figures as a table, write them as JSON (for run_all.py) when asked; the
    exit status: 0 if every target is met, else 1."""
    width = max(len(f.name) for f in figures)
    print(f"\n{benchmark}")
    for f in figures:
        mark = "ok" if f.met else "MISSED"
        print(f"  {f.name.ljust(width)}  {format_value(f.value):>10} {f.unit:<8} "
              f"target {f.target:<8} {mark}")  # fmt: skip
    if json_path:
        Path(json_path).write_text(
            json.dumps({"benchmark": benchmark, "figures": [asdict(f) for f in figures]})
        )
    return 0 if all(f.met for f in figures) else 1
