#!/usr/bin/env python3
"""A reaction-wheel node in Python: the decentralized dot-product law of thesis ch. 10.

Run it in place of `adcs-wheel` for wheel rw4 (see README, "Write your own wheel node"):

    adcs run scenarios/roll30.toml --transport ipc --wheel-exec "rw4=.venv/bin/python examples/python/wheel_node.py"

Each step the wheel knows only its own axis w, its limits and what the attitude bus carries.
The PD torque L of eq. 146 comes from the Rust control crate (`wheel.control_torque`, bit for bit
what adcs-wheel computes); the rest is written here.
"""

import sys

from adcs_bus import messages as m
from adcs_bus.wheel import momentum_of, run_wheel

REGULATING = m.AttitudeBus.VALID_ESTIMATE | m.AttitudeBus.VALID_REFERENCE | m.AttitudeBus.VALID_GAINS


def dot_law(attitude, telemetry, modes, wheel):
    """The motor torque command of this wheel [N m] for one step."""
    # Hold (0 N m, motor powered) on a stuck or unpowered rotor, invalid bus data, regulation off.
    if telemetry.wheel_id == wheel.id and telemetry.status in (m.WheelHealth.STUCK, m.WheelHealth.UNPOWERED):
        return 0.0
    if attitude.valid & REGULATING != REGULATING or not attitude.valid & m.AttitudeBus.FLAG_REGULATION_ON:
        return 0.0
    if modes.valid & m.ModeState.VALID_MODES and not modes.flags & m.MODE_FLAG_REGULATION:
        return 0.0
    control = wheel.control_torque(attitude)  # L, eq. 146
    if control is None:
        return 0.0
    w = wheel.axis_b
    u = w[0] * control[0] + w[1] * control[1] + w[2] * control[2]  # own share u = w·L, eq. 132
    u = u + 0.0  # no momentum management (eq. 179 off); like Rust, this also turns -0 into +0
    u = min(max(u, -wheel.max_torque_nm), wheel.max_torque_nm)  # torque limit
    h = momentum_of(telemetry, wheel.id)
    if h is not None and abs(h) >= wheel.max_momentum_nms and u * h > 0.0:
        u = 0.0  # at the momentum limit: no torque that would increase |H|
    return u


if __name__ == "__main__":
    sys.exit(run_wheel(dot_law))
