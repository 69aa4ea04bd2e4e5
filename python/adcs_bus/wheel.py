"""The wheel node protocol of docs/bus-protocol.md, with the law as a Python function.

`run_wheel(law)` parses the arguments the launcher gives `adcs-wheel`
(`--run R --scenario S [--seed N] --wheel NAME [--axis X,Y,Z --id I]`), opens the ports in the
protocol's order, waits for the subscribers each publisher needs, and for every step k of the
wheel's span: wakes on `ModeState(k)`, reads the membership list (a `Left`/`Lost` of its own id
ends the loop), takes `AttitudeBus(k)` and its `WheelTelemetry(k)`, calls
`law(attitude, telemetry, modes, wheel)` for the torque and sends `WheelCommand(k)` then
`WheelStatus(k)`. At the end it waits for the recorder to leave (or, when taken off the bus,
for its command service to lose its subscribers). Exit codes: 0, 1 failed, 2 bad arguments,
130 on SIGINT/SIGTERM.
"""

import argparse
import math
import sys
import time

from . import messages as m
from .bus import BusError, BusNode, RunConfig, Terminated
from .law import DISTRIBUTION_DOT, WheelLaw

STEP_TIMEOUT_S = 30.0
STARTUP_TIMEOUT_S = 60.0
DRAIN_TIMEOUT_S = 120.0


class Wheel:
    """What the law may use: this wheel's configuration and the Rust eq. 146 torque."""

    def __init__(self, config, law):
        self.id = config.id
        self.axis_b = tuple(config.axis_b)
        self.max_torque_nm = config.max_torque_nm
        self.max_momentum_nms = config.max_momentum_nms
        self._law = law

    def control_torque(self, attitude):
        """`L` of eq. 146 [N m] (motor-on-wheel, body axes), or None when unusable."""
        return self._law.control_torque(attitude)


def momentum_of(telemetry, wheel_id):
    """The measured rotor momentum [N m s], or None when the telemetry carries none."""
    if (
        telemetry.wheel_id == wheel_id
        and telemetry.valid & m.WheelTelemetry.VALID_SPEED
        and math.isfinite(telemetry.momentum_nms)
    ):
        return telemetry.momentum_nms
    return None


def read_membership(sub, k):
    """The membership changes of step k, read up to the end-of-step marker (valid == 0)."""
    changes = []
    while True:
        msg = sub.wait_for_step(k, STEP_TIMEOUT_S)
        if not msg.valid & m.Membership.VALID_MEMBERSHIP:
            return changes
        changes.append(msg)


def removes(changes, wheel_id):
    return any(
        c.wheel_id == wheel_id and c.change in (m.MembershipChange.LEFT, m.MembershipChange.LOST)
        for c in changes
    )


def join(membership, announce, config):
    """Announces a hot-plugged wheel; returns the step at which the plant put it on the bus."""
    announce.wait_for_subscribers(m.WHEEL_PUBLISHER_SUBSCRIBERS["WheelAnnounce"], STARTUP_TIMEOUT_S)
    last_seen = None
    while (msg := membership.receive()) is not None:
        last_seen = msg.step
    announce.send(config.announce)
    start = time.monotonic()
    first_after = None
    while True:
        msg = membership.receive()
        if msg is None:
            if time.monotonic() - start > STARTUP_TIMEOUT_S:
                raise BusError(f"no membership list within {STARTUP_TIMEOUT_S} s of the join announcement")
            time.sleep(0.001)
        elif msg.valid & m.Membership.VALID_MEMBERSHIP:
            if msg.wheel_id == config.id and msg.change == m.MembershipChange.JOINED:
                return msg.step
        else:
            if first_after is None:
                first_after = last_seen if last_seen is not None else msg.step
            if msg.step >= first_after + m.JOIN_WINDOW_STEPS:
                raise BusError(f"the plant did not take wheel id {config.id} on the bus (see the plant's message)")


def _parse(argv):
    p = argparse.ArgumentParser(description="A wheel node of an adcs ipc run (the launcher gives the arguments)")
    p.add_argument("--run", required=True)
    p.add_argument("--scenario", required=True)
    p.add_argument("--seed", type=int)
    p.add_argument("--wheel", required=True)
    p.add_argument("--axis")
    p.add_argument("--id", type=int)
    # The wheel node's configuration as JSON (what `adcs-wheel` reads instead of the scenario);
    # this node derives its own from the scenario through the wheel-law library.
    p.add_argument("--config")
    # The run's watchdog [s]: how long an input may be late before the node gives up.
    p.add_argument("--watchdog-s", type=float, default=STEP_TIMEOUT_S)
    return p.parse_args(argv)


def _wait_for_recorder_exit(node):
    start = time.monotonic()
    while node.peer_alive_count("recorder") > 0:
        if time.monotonic() - start > DRAIN_TIMEOUT_S:
            raise BusError(f"the recorder did not finish within {DRAIN_TIMEOUT_S} s")
        time.sleep(0.002)


def _wait_unsubscribed(publisher):
    start = time.monotonic()
    while publisher.subscriber_count() > 0:
        if time.monotonic() - start > DRAIN_TIMEOUT_S:
            raise BusError(f"{publisher.name} still has subscribers after {DRAIN_TIMEOUT_S} s")
        time.sleep(0.002)


def _run(args, law_fn):
    law = WheelLaw()
    # Same arithmetic as every Rust process of the run (flush-to-zero), for this thread.
    law.flush_subnormals_to_zero()
    live_axis = None
    if (args.axis is None) != (args.id is None):
        raise ValueError("--axis and --id go together (a hot-plugged wheel)")
    if args.axis is not None:
        parts = args.axis.split(",")
        if len(parts) != 3:
            raise ValueError(f"--axis {args.axis!r}: expected three numbers X,Y,Z")
        live_axis = [float(x) for x in parts]
    config = law.wheel_config(args.scenario, args.wheel, live_axis, args.id or 0)
    if config.distribution != DISTRIBUTION_DOT or config.momentum_management:
        raise ValueError(
            f"{args.scenario}: wheel {args.wheel} asks for another distribution law or momentum "
            f"management; this node implements the dot law of eq. 132 only"
        )
    wheel = Wheel(config, law)
    node = BusNode(RunConfig(args.run), f"wheel-{args.wheel}")
    # Subscribers before publishers; only ModeState wakes the node (its causally last input).
    membership = node.subscriber("Membership")
    attitude = node.subscriber("Attitude")
    modes = node.subscriber("Modes", woken=True)
    telemetry = node.subscriber("WheelTelemetry", config.id)
    command = node.publisher("WheelCommand", config.id)
    status = node.publisher("WheelStatus")
    if config.live:
        start, end = join(membership, node.publisher("WheelAnnounce"), config), config.steps
    else:
        start, end = config.start_step, config.end_step
    command.wait_for_subscribers(m.WHEEL_PUBLISHER_SUBSCRIBERS["WheelCommand"], STARTUP_TIMEOUT_S)
    status.wait_for_subscribers(m.WHEEL_PUBLISHER_SUBSCRIBERS["WheelStatus"], STARTUP_TIMEOUT_S)
    removed = end < config.steps
    for k in range(start, end):
        modes.wait_for_arrival(k, args.watchdog_s)
        if k > start and removes(read_membership(membership, k), config.id):
            removed = True
            break
        att = attitude.wait_for_step(k, args.watchdog_s)
        tlm = telemetry.wait_for_step(k, args.watchdog_s)
        mode = modes.wait_for_step(k, args.watchdog_s)
        torque = float(law_fn(att, tlm, mode, wheel))
        h = momentum_of(tlm, config.id)
        # Command before status: the mtq's dipole then follows every command of the step.
        command.send(m.WheelCommand(step=k, wheel_id=config.id, valid=m.WheelCommand.VALID_TORQUE, torque_cmd_nm=torque))
        status.send(
            m.WheelStatus(
                step=k,
                wheel_id=config.id,
                valid=m.WheelStatus.VALID_MOMENTUM if h is not None else 0,
                momentum_nms=h if h is not None else 0.0,
                axis_b=config.axis_b,
            )
        )
    if removed:
        _wait_unsubscribed(command)
    else:
        _wait_for_recorder_exit(node)


def run_wheel(law_fn, argv=None, program="wheel_node"):
    """Runs a wheel node whose torque is `law_fn(attitude, telemetry, modes, wheel)`; returns the
    exit code."""
    try:
        args = _parse(argv)
    except SystemExit as e:
        return 2 if e.code else 0
    try:
        _run(args, law_fn)
        return 0
    except Terminated:
        return 130
    except (ValueError, OSError) as e:
        print(f"{program}: error: {e}", file=sys.stderr)
        return 2
    except BusError as e:
        print(f"{program}: error: {e}", file=sys.stderr)
        return 1
