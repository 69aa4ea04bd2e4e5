"""The attitude bus over iceoryx2, as the Rust crate `adcs-bus` runs it (docs/bus-protocol.md).

Known gaps of the iceoryx2 0.10 Python binding, and what this module does instead:
- no back-pressure handler on a publisher: publishers use `RetryUntilDelivered` without a
  time limit (a consumer that dies has failed the run; the launcher kills the rest after its
  grace period);
- error variants only as text: errors are re-raised as `BusError` with the iceoryx2 text and
  the service name;
- a received sample must be released at once (services allow one borrowed sample): every
  receive copies the payload out and calls `sample.delete()` before returning.
"""

import ctypes
import os
import time

import iceoryx2 as iox

from . import messages as m

# iceoryx2 warns on every process that it uses its default config (no file): that is the
# protocol (docs/bus-protocol.md), not a problem. Errors still show; `IOX2_LOG_LEVEL` overrides.
iox.set_log_level_from_env_or(iox.LogLevel.Error)



def default_root_dir():
    """The per-user run directory `/tmp/adcs-<effective uid>` (Rust: `adcs_bus::user_dir`);
    each run has its iceoryx2 root in a subdirectory named by its run id."""
    return f"/tmp/adcs-{os.geteuid()}"


def _value(attr):
    """A binding attribute that is a getter in some classes and a method in others."""
    return attr() if callable(attr) else attr


class BusError(Exception):
    """A bus operation failed; the message names the service and the cause."""


class Terminated(BusError):
    """SIGINT/SIGTERM was received (exit code 130)."""


class RunConfig:
    """The iceoryx2 namespace of run `run_id`: prefix `adcs_<run_id>_`, root
    `<root_dir>/<run_id>/` (the same for every process of the run; `root_dir` defaults to
    `default_root_dir()`)."""

    def __init__(self, run_id, root_dir=None):
        ok = 0 < len(run_id) <= 20 and all(c.isascii() and (c.isalnum() or c in "_-") for c in run_id)
        if not ok:
            raise BusError(f"invalid run id {run_id!r}: expected 1..=20 characters of [A-Za-z0-9_-]")
        self.run_id = run_id
        self.prefix = f"adcs_{run_id}_"
        self.root_path = os.path.join(root_dir or default_root_dir(), run_id) + "/"

    def iceoryx_config(self):
        """Defaults (no config file) with this run's prefix and root path."""
        cfg = iox.config.default()
        cfg.global_cfg.prefix = iox.FileName.new(self.prefix)
        cfg.global_cfg.root_path = iox.Path.new(self.root_path)
        return cfg


class BusNode:
    """One process's node in the run."""

    def __init__(self, run, name):
        self.run = run
        self.name = name
        self.config = run.iceoryx_config()
        try:
            self.node = (
                iox.NodeBuilder.new()
                .name(iox.NodeName.new(name))
                .config(self.config)
                .create(iox.ServiceType.Ipc)
            )
        except Exception as e:  # the binding reports variants only as text
            raise BusError(f"node {name!r} of run {run.run_id}: {e}") from e
        if self.peer_alive_count(name) > 1:
            raise BusError(f"node name {name!r} is already used by an alive node of run {run.run_id}")

    def _states(self):
        return iox.Node.list(iox.ServiceType.Ipc, self.config)

    def peer_alive_count(self, name):
        """Alive nodes of the run named `name`."""
        n = 0
        for state in self._states():
            if isinstance(state, iox.NodeState.Alive):
                # The binding exposes the view as `._0`; getters and methods vary by class.
                details = _value(state._0.details)
                if details is not None and _value(details.name).as_str() == name:
                    n += 1
        return n

    def check_termination(self):
        """Raises `Terminated` once SIGINT/SIGTERM was received."""
        try:
            self.node.wait(iox.Duration.from_millis(0))
        except Exception as e:
            raise Terminated("termination requested (SIGINT/SIGTERM)") from e

    def _open_pubsub(self, spec, name):
        verifier = iox.AttributeVerifier.new().require(
            iox.AttributeKey.new(m.LAYOUT_HASH_KEY),
            iox.AttributeValue.new(f"{spec.message.LAYOUT_HASH:016x}"),
        )
        try:
            return (
                self.node.service_builder(iox.ServiceName.new(name))
                .publish_subscribe(spec.message)
                .max_publishers(spec.max_publishers)
                .max_subscribers(spec.max_subscribers)
                .max_nodes(spec.max_nodes)
                .history_size(spec.history_size)
                .subscriber_max_buffer_size(spec.subscriber_buffer_size)
                .subscriber_max_borrowed_samples(m.SUBSCRIBER_MAX_BORROWED_SAMPLES)
                .enable_safe_overflow(spec.safe_overflow)
                .open_or_create_with_attributes(verifier)
            )
        except Exception as e:
            raise BusError(
                f"opening service {name!r} ({spec.message.TYPE_NAME}, layout hash "
                f"{spec.message.LAYOUT_HASH:016x}): {e} (IncompatibleAttributes means another "
                f"layout: regenerate adcs_bus.messages from the same adcs)"
            ) from e

    def _open_event(self, spec, name):
        try:
            return (
                self.node.service_builder(iox.ServiceName.new(name))
                .event()
                .max_notifiers(spec.max_notifiers)
                .max_listeners(spec.max_listeners)
                .max_nodes(spec.max_nodes)
                .event_id_max_value(m.EVENT_ID_MAX)
                .open_or_create()
            )
        except Exception as e:
            raise BusError(f"opening event service {name!r}: {e}") from e

    def publisher(self, service, wheel_id=None):
        """A publisher on `service` (a key of `messages.SERVICES`)."""
        spec = m.SERVICES[service]
        name = spec.name(wheel_id)
        factory = self._open_pubsub(spec, name)
        events = self._open_event(spec, name)
        port = iox.PortName.new(self.name)
        pub = (
            factory.publisher_builder()
            .name(port)
            .backpressure_strategy(iox.BackpressureStrategy.RetryUntilDelivered)
            .create()
        )
        notifier = events.notifier_builder().name(port).create()
        return Publisher(self, factory, events, pub, notifier, name)

    def subscriber(self, service, wheel_id=None, woken=False):
        """A subscriber on `service`; `woken=True` adds a listener (the node's one waking
        input), else it is polled."""
        spec = m.SERVICES[service]
        name = spec.name(wheel_id)
        factory = self._open_pubsub(spec, name)
        events = self._open_event(spec, name)
        port = iox.PortName.new(self.name)
        sub = factory.subscriber_builder().name(port).buffer_size(spec.subscriber_buffer_size).create()
        listener = events.listener_builder().name(port).create() if woken else None
        return Subscriber(self, factory, events, sub, listener, name, spec.message)


    def tap_subscriber(self, service):
        """A polled subscriber on the monitor tap of `service` (a key of `messages.TAPS`): it
        may miss samples (the tap overflows safely) and never holds the run back."""
        spec = m.TAPS[service]
        factory = self._open_pubsub(spec, spec.name_pattern)
        events = self._open_event(spec, spec.name_pattern)
        port = iox.PortName.new(self.name)
        sub = factory.subscriber_builder().name(port).buffer_size(spec.subscriber_buffer_size).create()
        return Subscriber(self, factory, events, sub, None, spec.name_pattern, spec.message)


class Publisher:
    """Publishes one message type and wakes the service's listeners."""

    def __init__(self, bus, factory, events, pub, notifier, name):
        self.bus, self.factory, self.events = bus, factory, events
        self.pub, self.notifier, self.name = pub, notifier, name

    def send(self, msg):
        """Delivers `msg` to every subscriber, then notifies (event id = step mod 256)."""
        try:
            self.pub.send_copy(msg)
            self.notifier.notify_with_custom_event_id(iox.EventId.new(msg.step % (m.EVENT_ID_MAX + 1)))
        except Exception as e:
            raise BusError(f"sending step {msg.step} on {self.name!r}: {e}") from e

    def subscriber_count(self):
        return _value(_value(self.factory.dynamic_config).number_of_subscribers)

    def wait_for_subscribers(self, n, timeout_s=60.0):
        """Start-up barrier: at least `n` subscribers (no history: earlier samples are lost)."""
        start = time.monotonic()
        while self.subscriber_count() < n:
            if time.monotonic() - start > timeout_s:
                raise BusError(f"{self.name!r}: {self.subscriber_count()} of {n} subscribers after {timeout_s} s")
            self.bus.check_termination()
            time.sleep(0.001)


class Subscriber:
    """Receives one message type, matched by step."""

    LIVENESS_PERIOD_S = 0.1
    POLL_S = 0.0002

    def __init__(self, bus, factory, events, sub, listener, name, message):
        self.bus, self.factory, self.events = bus, factory, events
        self.sub, self.listener, self.name, self.message = sub, listener, name, message
        self.pending = []
        self.seen_publisher = False

    def _receive_raw(self):
        sample = self.sub.receive()
        if sample is None:
            return None
        msg = self.message()
        ctypes.memmove(ctypes.addressof(msg), sample.payload_ptr, ctypes.sizeof(self.message))
        sample.delete()  # one borrowed sample per subscriber: release at once
        return msg

    def receive(self):
        """The next message in arrival order, or None."""
        if self.pending:
            return self.pending.pop(0)
        return self._receive_raw()

    def _drain(self):
        while True:
            msg = self._receive_raw()
            if msg is None:
                return
            self.pending.append(msg)

    def _take_step(self, step):
        while self.pending:
            s = self.pending[0].step
            if s < step:
                self.pending.pop(0)
            elif s == step:
                return self.pending.pop(0)
            else:
                raise BusError(f"waiting for step {step} on {self.name!r}, but step {s} arrived first")
        return None

    def publisher_count(self):
        return _value(_value(self.factory.dynamic_config).number_of_publishers)

    def _wait_until(self, step, ready, timeout_s):
        found = ready(step)
        if found is not None:
            return found
        start = time.monotonic()
        next_liveness = start + self.LIVENESS_PERIOD_S
        while True:
            if self.listener is not None:
                self.listener.try_wait()
            self._drain()
            found = ready(step)
            if found is not None:
                return found
            publishers = self.publisher_count()
            self.seen_publisher |= publishers > 0
            now = time.monotonic()
            if now >= next_liveness:
                next_liveness = now + self.LIVENESS_PERIOD_S
                self.bus.check_termination()
                if self.seen_publisher and publishers == 0:
                    self._drain()
                    found = ready(step)
                    if found is not None:
                        return found
                    raise BusError(f"service {self.name!r} lost its publisher while waiting for step {step}")
            if now - start > timeout_s:
                raise BusError(f"no message of step {step} on {self.name!r} within {timeout_s} s")
            slice_s = max(0.0, min(next_liveness, start + timeout_s) - now)
            if self.listener is None:
                time.sleep(min(slice_s, self.POLL_S))
            else:
                self.listener.timed_wait(iox.Duration.from_micros(int(slice_s * 1e6)))

    def wait_for_step(self, step, timeout_s=30.0):
        """The message of `step`: older ones are discarded, a later one first is an error."""
        return self._wait_until(step, self._take_step, timeout_s)

    def wait_for_arrival(self, step, timeout_s=30.0):
        """Blocks until a message of `step` or later is in (it stays queued)."""
        return self._wait_until(
            step, lambda s: True if any(p.step >= s for p in self.pending) else None, timeout_s
        )
