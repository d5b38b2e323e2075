#!/usr/bin/env python3
"""The overhead of one law.torque call from Python over the C++ law: the
median per-call time of batches of calls, on the same task at the same state,
from Python (natmo.Law.torque) and from C++ (bench_law_call).

    PYTHONPATH=build/python /usr/bin/python3 bench/python/law_overhead.py \
        [--cli build/bench/python/bench_law_call] [TASK_FILE ...]

Default tasks: tasks/panda_reach.natmo and tasks/planar2r_local_minimum.natmo.
Run it on a quiet machine: the figures are wall-clock medians.
"""
import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import natmo

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BATCHES, CALLS = 51, 10000


def python_ns(path):
    program = natmo.compile(path)
    law = program.law()
    q = program.start()
    qd = np.full(law.dof, 0.1)
    per_call = []
    for _ in range(BATCHES):
        start = time.perf_counter_ns()
        for _ in range(CALLS):
            law.torque(q, qd)
        per_call.append((time.perf_counter_ns() - start) / CALLS)
    return statistics.median(per_call)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("tasks", nargs="*", default=[
        os.path.join(ROOT, "tasks", "panda_reach.natmo"),
        os.path.join(ROOT, "tasks", "planar2r_local_minimum.natmo")])
    parser.add_argument("--cli", default=os.path.join(
        ROOT, "build", "bench", "python", "bench_law_call"),
        help="the bench_law_call executable")
    args = parser.parse_args()
    print(f"{'task':40} {'C++ ns':>8} {'Python ns':>10} {'overhead ns':>12}")
    for path in args.tasks:
        cpp = float(subprocess.run([args.cli, path], check=True,
                                   capture_output=True, text=True).stdout)
        py = python_ns(path)
        print(f"{os.path.basename(path):40} {cpp:8.0f} {py:10.0f} {py - cpp:12.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
