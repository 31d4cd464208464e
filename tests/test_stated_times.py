"""Every time the README's first screen and notebook section state is a measurement's: the smoke run's from
benchmarks/first_screen.json (`python benchmarks/first_screen.py`), each notebook's from its stored last line."""

from __future__ import annotations

import json
import re
from pathlib import Path

ROOT = Path(__file__).parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def stored_notebook_seconds(name: str) -> int:
    cells = json.loads((ROOT / "notebooks" / f"{name}.ipynb").read_text(encoding="utf-8"))["cells"]
    text = "".join("".join(o.get("text", [])) for c in cells if c["cell_type"] == "code" for o in c["outputs"])
    return int(re.findall(r"notebook ran in (\d+) s", text)[-1])


def test_the_smoke_times_are_the_measured_ones():
    measured = json.loads((ROOT / "benchmarks" / "first_screen.json").read_text(encoding="utf-8"))
    first_screen = README[: README.index("## In Python")]
    assert f"about {measured['smoke_cold_s']} s on 2 CPU cores" in first_screen
    stated = re.search(r"it took (\d+) s the first time .* and (\d+) s once its compiled", first_screen, re.S)
    assert stated and (int(stated[1]), int(stated[2])) == (measured["smoke_cold_s"], measured["smoke_cached_s"])
    python = README[README.index("## In Python") : README.index("## Concepts")]
    assert f"about {measured['snippet_min']} min on 2 CPU cores" in python


def test_the_notebook_times_are_their_stored_outputs():
    section = README[README.index("## Notebooks") : README.index("## Tests")]
    stated = dict(re.findall(r"(0\d) in (\d+) s", section))
    names = sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))
    assert sorted(stated) == [n[:2] for n in names], stated
    for name in names:
        assert int(stated[name[:2]]) == stored_notebook_seconds(name), name
