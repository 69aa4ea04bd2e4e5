"""Watch a live `adcs run --transport ipc`: print its attitude errors as the run goes.

    target/release/adcs run scenarios/roll30.toml --transport ipc --speed 20 &
    python examples/python/monitor.py              # the only run going (else --run ID, --out DIR)

The monitor reads the run's monitor taps (`adcs/tap/...`, docs/bus-protocol.md), which the
recorder fills with every step it has recorded. A tap overflows safely: a monitor that is slow,
stopped or killed misses samples, but never holds the run back, and the run's files are the same
with or without monitors. Exit: when the run ends, on Ctrl-C, or after --seconds.
"""

import argparse
import glob
import json
import math
import os
import sys
import time

from adcs_bus import messages as m
from adcs_bus.bus import BusError, BusNode, RunConfig, Terminated, default_root_dir


def angle_deg(q, p):
    """Rotation angle between two unit quaternions (scalar last) [deg]."""
    dot = abs(sum(a * b for a, b in zip(q, p)))
    return math.degrees(2.0 * math.acos(min(1.0, dot)))


def find_run(run_id, out):
    """The registry entry of the run to watch (`adcs ps` lists them)."""
    entries = []
    for path in glob.glob(os.path.join(default_root_dir(), "runs.d", "*.json")):
        try:
            with open(path) as f:
                entries.append(json.load(f))
        except (OSError, ValueError):
            continue  # a run that is just starting or ending
    if run_id:
        entries = [e for e in entries if e.get("run_id") == run_id]
    elif out:
        entries = [e for e in entries if os.path.realpath(e.get("out", "")) == os.path.realpath(out)]
    if len(entries) != 1:
        found = ", ".join(f"{e.get('run_id')} ({e.get('out')})" for e in entries) or "none"
        raise ValueError(f"expected one running run to watch, found {found}: give --run ID or --out DIR")
    return entries[0]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    p.add_argument("--run", help="run id (see `adcs ps`)")
    p.add_argument("--out", help="the run's output directory, instead of its id")
    p.add_argument("--every-s", type=float, default=60.0, help="simulated seconds between two lines")
    p.add_argument("--seconds", type=float, help="stop after this many wall-clock seconds")
    p.add_argument("--wait-s", type=float, default=0.0, help="wait this long for the run to start")
    args = p.parse_args(argv)
    try:
        deadline = time.monotonic() + args.wait_s
        while True:
            try:
                entry = find_run(args.run, args.out)
                break
            except ValueError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.05)
        registry = os.path.join(default_root_dir(), "runs.d", entry["run_id"] + ".json")
        node = BusNode(RunConfig(entry["run_id"]), f"monitor-{os.getpid()}")
        truth = node.tap_subscriber("Truth")
        attitude = node.tap_subscriber("Attitude")
        print(f"watching run {entry['run_id']} ({entry.get('scenario')})", flush=True)
        started = time.monotonic()
        truths, next_t_s = {}, 0.0
        while os.path.exists(registry):
            if args.seconds is not None and time.monotonic() - started > args.seconds:
                break
            node.check_termination()
            while (t := truth.receive()) is not None:
                truths[t.step] = t
            while (a := attitude.receive()) is not None:
                t = truths.get(a.step)
                t_s = a.t_ns * 1e-9
                if t is None or t_s < next_t_s:
                    continue
                next_t_s = t_s + args.every_s
                print(
                    f"t = {t_s:8.1f} s  step {a.step:6d}  pointing error {angle_deg(t.q_true_bi, a.q_desired_bi):8.4f} deg"
                    f"  estimation error {angle_deg(t.q_true_bi, a.q_est_bi):7.4f} deg",
                    flush=True,
                )
            # Keep only recent truths (the two taps are read independently).
            if len(truths) > 64:
                for step in sorted(truths)[:-64]:
                    del truths[step]
            time.sleep(0.05)
        return 0
    except Terminated:
        return 130
    except ValueError as e:
        print(f"monitor: error: {e}", file=sys.stderr)
        return 2
    except BusError as e:
        print(f"monitor: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
