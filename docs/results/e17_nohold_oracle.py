"""e16_oracle.py's oracles without the loop's bias hold, optionally with the wheel speeds before
the DBC's quantum: the figures of docs/results.md "The uphill stop with both ideal sensors"
("The row's grade at the start, with the hold removed").

    PYTHONPATH=<a copy of src without the .so files> \
        python docs/results/e17_nohold_oracle.py [--hold] [--unquantised] E16_ORACLE_ARGS...

Runs :func:`e16_oracle.main` with the remaining arguments (e.g. ``--oracle grade-start
--overlay ... --sim ...``) after patching :func:`torque_observer.observer.aided.grade_settling`
as ``core`` calls it to False (no hold; ``--hold``: as it is) and, with ``--unquantised``, the
decoded wheel speeds to the injector's values before the encoding (e17_coast.py's patch).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import e16_oracle
import e17_coast

from torque_observer import inputs
from torque_observer.observer import core


def main(argv: list[str]) -> None:
    rest = [x for x in argv if x not in ("--hold", "--unquantised")]
    if "--hold" not in argv:
        core.grade_settling = lambda a, s, gam: False
    if "--unquantised" in argv:
        inputs.InputState.read = e17_coast.read
        e17_coast.RUN["unq"] = True
        orig = e16_oracle.run_scenario

        def run_scenario(name, cfg, traffic=None, **kw):
            sm = traffic.samples["WheelSpeeds"]
            e17_coast.RUN["exact"] = {
                round(float(sm["frame_time"][k]), 9):
                    tuple(float(sm[f"WheelSpeed_{w}"][k]) for w in e17_coast.WHEELS)
                for k in range(len(sm["frame_time"]))}
            return orig(name, cfg, traffic=traffic, **kw)

        e16_oracle.run_scenario = run_scenario
    e16_oracle.main(rest)
    if "--unquantised" in argv:
        print(f"wheel-speed frames unquantised: {e17_coast.RUN['hits']}")


if __name__ == "__main__":
    main(sys.argv[1:])
