"""The Rust wheel law through its C ABI (`libadcs_wheel_law.so`, crate `crates/wheel-law`).

Why a C ABI: eq. 146 (quaternion error, gains from the inertia estimate) rounds in nalgebra's
order of operations; calling the code `adcs-wheel` runs makes a Python node bit-identical by
construction, where a prose specification would break silently on any change of that order.
What a user writes in Python is the rest of the law (hold rules, the dot share, the limits).

The library is looked up in `$ADCS_WHEEL_LAW_LIB`, else next to the `adcs` executable
(`$ADCS_BIN_DIR`, which the launcher sets for `--wheel-exec`, or its `deps/`), else in
`target/release` and `target/debug` (and their `deps/`) of the current directory.
"""

import ctypes
import os

from . import messages as m


class WheelLawConfig(ctypes.Structure):
    """Mirror of `adcs_wheel_law::WheelLawConfig` (size checked against the library)."""

    _fields_ = [
        ("id", ctypes.c_uint32),
        ("distribution", ctypes.c_uint32),
        ("axis_b", ctypes.c_double * 3),
        ("max_torque_nm", ctypes.c_double),
        ("max_momentum_nms", ctypes.c_double),
        ("momentum_management", ctypes.c_uint32),
        ("live", ctypes.c_uint32),
        ("start_step", ctypes.c_uint64),
        ("end_step", ctypes.c_uint64),
        ("steps", ctypes.c_uint64),
        ("announce", m.WheelAnnounce),
    ]


DISTRIBUTION_DOT = 0
LIBRARY = "libadcs_wheel_law.so"


def _find_library():
    explicit = os.environ.get("ADCS_WHEEL_LAW_LIB")
    if explicit:
        return explicit
    # Cargo leaves a dependency's cdylib in `deps/` next to the binaries.
    bins = [os.environ.get("ADCS_BIN_DIR", ""), "target/release", "target/debug"]
    dirs = [d2 for d in bins if d for d2 in (d, os.path.join(d, "deps"))]
    for d in dirs:
        if d and os.path.isfile(os.path.join(d, LIBRARY)):
            return os.path.join(d, LIBRARY)
    raise OSError(
        f"{LIBRARY} not found (looked in $ADCS_WHEEL_LAW_LIB, {dirs}): build it with "
        f"`cargo build --release`"
    )


class WheelLaw:
    """The loaded library."""

    def __init__(self, path=None):
        self.path = path or _find_library()
        lib = ctypes.CDLL(self.path)
        lib.adcs_wheel_law_abi_version.restype = ctypes.c_uint32
        lib.adcs_wheel_law_config_size.restype = ctypes.c_size_t
        lib.adcs_control_torque.restype = ctypes.c_int32
        lib.adcs_control_torque.argtypes = [ctypes.POINTER(m.AttitudeBus), ctypes.POINTER(ctypes.c_double)]
        lib.adcs_wheel_config.restype = ctypes.c_int32
        lib.adcs_wheel_config.argtypes = [
            ctypes.c_char_p, ctypes.c_char_p, ctypes.POINTER(ctypes.c_double), ctypes.c_uint32,
            ctypes.POINTER(WheelLawConfig), ctypes.c_char_p, ctypes.c_size_t,
        ]
        version = lib.adcs_wheel_law_abi_version()
        if version != m.WHEEL_LAW_ABI_VERSION:
            raise OSError(f"{self.path}: ABI version {version}, adcs_bus expects {m.WHEEL_LAW_ABI_VERSION}")
        if lib.adcs_wheel_law_config_size() != ctypes.sizeof(WheelLawConfig):
            raise OSError(f"{self.path}: WheelLawConfig size differs from adcs_bus.law's mirror")
        self.lib = lib

    def flush_subnormals_to_zero(self):
        """The floating-point mode of every Rust process of a run (call once, at start)."""
        self.lib.adcs_flush_subnormals_to_zero()

    def control_torque(self, attitude):
        """`L` of eq. 146 [N m] as a 3-tuple, or None when the bus data are unusable."""
        out = (ctypes.c_double * 3)()
        rc = self.lib.adcs_control_torque(ctypes.byref(attitude), out)
        return (out[0], out[1], out[2]) if rc == 0 else None

    def wheel_config(self, scenario_path, wheel, live_axis=None, live_id=0):
        """The wheel's configuration as `adcs-wheel` derives it from the scenario."""
        out = WheelLawConfig()
        err = ctypes.create_string_buffer(512)
        axis = (ctypes.c_double * 3)(*live_axis) if live_axis is not None else None
        rc = self.lib.adcs_wheel_config(
            os.fsencode(scenario_path), wheel.encode(), axis, live_id, ctypes.byref(out), err, len(err)
        )
        if rc != 0:
            raise ValueError(err.value.decode(errors="replace"))
        return out
