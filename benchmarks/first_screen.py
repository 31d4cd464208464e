"""The README's first-screen times, measured: the smoke run as the README gives it, with an empty compilation cache
and then with its programs cached, and the README's Python snippet (its output folder made a temporary one), on
this machine. Writes benchmarks/first_screen.json, which the README quotes
(tests/test_stated_times.py holds the two to each other).

    python benchmarks/first_screen.py            # about a minute on 2 CPU cores
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "first_screen.json"
COMMAND = ["mjx-khepera", "run", "--config", "configs/smoke.yaml"]  # as the README's first screen gives it


def timed(command: list[str], cache: str, out: str) -> float:
    """Wall seconds of one command, its compilation cache and output folder given."""
    env = os.environ | {"MJX_KHEPERA_CACHE": cache}
    start = time.perf_counter()
    subprocess.run([*command, "--out", out, "--quiet"], cwd=ROOT, env=env, check=True, capture_output=True)
    return time.perf_counter() - start


def snippet(readme: str, out: str) -> str:
    """The README's Python snippet (the block under "In Python"), writing into `out`."""
    block = readme[readme.index("## In Python") :].split("```python\n", 1)[1].split("```", 1)[0]
    return block.replace('"runs/mine"', repr(out))


def main() -> int:
    scratch = Path(tempfile.mkdtemp(prefix="first_screen_"))
    try:
        cache = str(scratch / "cache")
        cold = timed(COMMAND, cache, str(scratch / "cold"))
        cached = timed(COMMAND, cache, str(scratch / "cached"))
        code = snippet((ROOT / "README.md").read_text(encoding="utf-8"), str(scratch / "mine"))
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True, capture_output=True)
        python_s = time.perf_counter() - start
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    record = {
        "command": " ".join(COMMAND),
        "machine": f"{os.cpu_count()} CPU cores, {platform.machine()}",
        "commit": commit.stdout.strip() or None,
        "smoke_cold_s": round(cold),
        "smoke_cached_s": round(cached),
        "snippet_min": round(python_s / 60, 1),
    }
    OUT.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(record))
    return 0


if __name__ == "__main__":
    sys.exit(main())
