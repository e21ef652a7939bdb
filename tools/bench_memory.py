#!/usr/bin/env python3
"""Benchmark: the daemon's resident memory after start-up, and what it is made of.

Usage: .venv/bin/python tools/bench_memory.py [--settle 3] [--runs 3]

Starts ``torque-observer run`` on a python-can ``virtual`` bus of its own (no traffic: the
loop's memory is flat under traffic, the flood test in the guest asserts that; what a process
holds is its start-up) and reads ``VmRSS``, ``RssAnon`` and ``RssFile`` from
``/proc/PID/status`` after ``--settle`` seconds, then stops it with SIGTERM. Three variants:

* ``run``: the daemon as installed (``torque-observer run``; its process keeps python-can's
  MF4 support out, ``torque_observer.cli.KEEP_OUT``);
* ``run, mf4 support loaded``: the same daemon with ``asammdf`` imported first, as every
  ``import can`` does when the ``mf4`` extra is installed and nothing keeps it out;
* ``imports only``: a process that imports the runtime's modules (MF4 support kept out) and
  stops there.

Prints the median over ``--runs`` of each, in kB. Linux only (``/proc``).
"""

from __future__ import annotations

import argparse
import signal
import statistics
import subprocess
import sys
import time

DAEMON = ["run", "-q", "-i", "virtual", "-c", "bench-memory"]
MAIN = "import sys; from torque_observer.cli import main; sys.argv[0] = 'torque-observer'; " \
       "sys.exit(main())"
VARIANTS = {
    "run": [sys.executable, "-c", MAIN, *DAEMON],
    "run, mf4 support loaded": [sys.executable, "-c", "import asammdf; " + MAIN, *DAEMON],
    "imports only": [sys.executable, "-c", "import sys; sys.modules['asammdf'] = None; "
                     "import can, cantools, numpy, yaml; "
                     "import torque_observer.runtime, torque_observer.codec; "
                     "import time; time.sleep(1e6)"],
}
FIELDS = ("VmRSS", "RssAnon", "RssFile")


def measure(argv: list[str], settle: float) -> dict[str, int]:
    p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        time.sleep(settle)
        if p.poll() is not None:
            raise SystemExit(f"{argv[2][:40]}...: exited {p.returncode}: "
                             f"{p.stderr.read().decode().strip()[-300:]}")  # type: ignore[union-attr]
        with open(f"/proc/{p.pid}/status") as f:
            status = dict(line.split(":", 1) for line in f)
        return {k: int(status[k].split()[0]) for k in FIELDS}
    finally:
        p.send_signal(signal.SIGTERM)
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--settle", type=float, default=3.0, help="seconds after the start [3]")
    ap.add_argument("--runs", type=int, default=3, help="runs of each variant [3]")
    a = ap.parse_args()
    print(f"{'variant':26s} " + " ".join(f"{k + ' [kB]':>14s}" for k in FIELDS))
    for name, argv in VARIANTS.items():
        runs = [measure(argv, a.settle) for _ in range(a.runs)]
        med = {k: int(statistics.median(r[k] for r in runs)) for k in FIELDS}
        print(f"{name:26s} " + " ".join(f"{med[k]:14d}" for k in FIELDS))


if __name__ == "__main__":
    main()
