"""What a benchmark measured, printed and, with ``--json [PATH]``, written as JSON for the
documentation's Performance page (default PATH: benchmarks/output/NAME.json).

A figure is a name, a value, its unit, optionally the bar it is held to (``bar``, with
``bar_kind`` "max" or "min") and a note. The file also records the command, the machine
(processor count, platform, Python) and when it ran, so a page built from it says where its
numbers come from.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

OUTPUT = Path(__file__).resolve().parent / "output"


def arguments(description: str, argv=None) -> argparse.Namespace:
    """The benchmarks' common command line: ``--json [PATH]``."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--json", nargs="?", const="", default=None, metavar="PATH",
                        help="also write the figures as JSON (default benchmarks/output/"
                             "NAME.json), which the documentation's Performance page reads")
    return parser.parse_args(argv)


class Report:
    """The figures of one benchmark run."""

    def __init__(self, name: str, title: str):
        self.name, self.title = name, title
        self.figures: list[dict] = []

    def add(self, name: str, value: float, unit: str, bar: float | None = None,
            bar_kind: str = "max", note: str = "") -> float:
        figure = {"name": name, "value": float(value), "unit": unit, "note": note}
        if bar is not None:
            figure.update(bar=float(bar), bar_kind=bar_kind,
                          met=bool(value <= bar if bar_kind == "max" else value >= bar))
        self.figures.append(figure)
        return value

    def document(self) -> dict:
        return {"benchmark": self.name, "title": self.title,
                "command": " ".join([Path(sys.argv[0]).as_posix(), *sys.argv[1:]]),
                "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                            "python": platform.python_version()},
                "figures": self.figures}

    def write(self, where: str | None) -> Path | None:
        """Write the JSON when ``where`` is not None ("" for the default path)."""
        if where is None:
            return None
        path = Path(where) if where else OUTPUT / f"{self.name}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.document(), indent=1) + "\n")
        print(f"wrote {path}")
        return path
