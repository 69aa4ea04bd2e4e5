"""Join an `adcs run --transport ipc` attitude bus from Python.

- `adcs_bus.messages`: the message structures, generated from the Rust definitions
  (`adcs bus schema --python`).
- `adcs_bus.bus`: the run's iceoryx2 configuration, services opened with the layout-hash
  attribute required, step-matched subscribers, publishers that notify.
- `adcs_bus.law`: the C ABI of the Rust wheel law (`libadcs_wheel_law.so`): the eq. 146 control
  torque and the wheel's configuration, bit for bit what `adcs-wheel` uses.
- `adcs_bus.wheel`: the wheel node protocol (docs/bus-protocol.md); `run_wheel(law)` runs a
  wheel node whose law is a Python function.
"""

from . import messages  # noqa: F401
