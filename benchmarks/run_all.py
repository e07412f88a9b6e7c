"""Run every benchmark in this folder, one after the other, and print their figures.

python benchmarks/run_all.py
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPTS = ("bench_decision.py", "bench_suite.py")


def main() -> int:
    here = Path(__file__).resolve().parent
    status = 0
    for name in SCRIPTS:
        print(f"== {name}", flush=True)
        status |= subprocess.run([sys.executable, str(here / name)], check=False).returncode
    return status


if __name__ == "__main__":
    sys.exit(main())
