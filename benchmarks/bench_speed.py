"""Per-stage and whole-pipeline speed, stereo 640x480, frames in memory, one core.

    .venv/bin/python benchmarks/bench_speed.py [--json] [--repeats N] [--size WxH]

The same as `handmimic bench speed` (src/handmimic/eval/speed.py).
"""

import sys

from handmimic.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "speed", *sys.argv[1:]]))
