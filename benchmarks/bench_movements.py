"""The paper's 17-movement table, measured (success by DESIGN.md's criterion).

    .venv/bin/python benchmarks/bench_movements.py [--json] [--sequences 20] [--workers N] [--noise S]

The same as `handmimic bench movements` (src/handmimic/eval/movements.py).
"""

import sys

from handmimic.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "movements", *sys.argv[1:]]))
