"""Load an adcs recording (`run.mcap`) into numpy arrays with the MCAP project's own readers.

    pip install './python[recordings]'         # mcap, mcap-ros2-support, numpy
    python examples/python/read_recording.py runs/latest/run.mcap              # the channels
    python examples/python/read_recording.py runs/latest/run.mcap /attitude    # one channel

The bus channels are ROS 2 CDR with `ros2msg` schemas named `adcs/msg/<Type>`: the decoder of
`mcap-ros2-support` builds them from the schema stored in the file, no adcs code is involved.
A field keeps its Rust name except a leading `_` (ROS 2 names start with a letter: `_pad` is
`pad`). The Foxglove views and the node log are JSON (`json_messages`).
"""

import json
import math
import sys

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


class JsonDecoderFactory:
    """Decodes the JSON channels (views, node log), so that a mixed file reads in one pass."""

    def decoder_for(self, message_encoding, _schema):
        return json.loads if message_encoding == "json" else None


def load(path, topics=None):
    """The CDR channels of a recording as `{topic: {field: array}}`, one row per message in
    log-time order: a scalar field is an array of shape (n,), a fixed array field (n, k)."""
    rows = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), JsonDecoderFactory()])
        for schema, channel, _message, decoded in reader.iter_decoded_messages(
            topics=topics, log_time_order=True
        ):
            if channel.message_encoding != "cdr":
                continue
            fields = rows.setdefault(channel.topic, {name: [] for name in decoded.__slots__})
            for name, values in fields.items():
                value = getattr(decoded, name)
                # uint8[N] decodes as bytes; keep it an (n, N) array (a wheel name is
                # zero-padded: `bytes(row).rstrip(b"\0").decode()` gives the text).
                values.append(list(value) if isinstance(value, (bytes, bytearray)) else value)
    return {topic: {name: np.array(v) for name, v in fields.items()} for topic, fields in rows.items()}


def json_messages(path, topic):
    """The messages of a JSON channel (`/views/...`, `/nodes`) as dicts."""
    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(topics=[topic]):
            if channel.message_encoding == "json":
                yield json.loads(message.data)


def run_metadata(path):
    """The `run` metadata record: scenario text, seed, adcs version, bus period."""
    with open(path, "rb") as f:
        for record in make_reader(f).iter_metadata():
            if record.name == "run":
                return dict(record.metadata)
    return {}


def pointing_error_deg(truth, attitude):
    """Angle between the true and the desired attitude of each step [deg] (quaternions
    body <- inertial, scalar last), for the steps both channels hold."""
    common, i, j = np.intersect1d(truth["step"], attitude["step"], return_indices=True)
    dot = np.abs(np.sum(truth["q_true_bi"][i] * attitude["q_desired_bi"][j], axis=1))
    return common, np.degrees(2.0 * np.arccos(np.minimum(dot, 1.0)))


def main(argv):
    if len(argv) not in (2, 3):
        print("\n".join(__doc__.strip().splitlines()[2:5]), file=sys.stderr)
        return 2
    path = argv[1]
    meta = run_metadata(path)
    print(f"{path}: scenario {meta.get('scenario', '?')}, seed {meta.get('seed', '?')}, "
          f"adcs {meta.get('adcs_version', '?')}")
    run = load(path, topics=[argv[2]] if len(argv) == 3 else None)
    for topic, fields in sorted(run.items()):
        n = len(fields["step"])
        shapes = ", ".join(f"{k}{list(v.shape[1:]) if v.ndim > 1 else ''}" for k, v in fields.items())
        print(f"{topic}: {n} messages, steps {fields['step'][0]}..{fields['step'][-1]}: {shapes}")
    if "/truth" in run and "/attitude" in run:
        steps, err = pointing_error_deg(run["/truth"], run["/attitude"])
        last = err[len(err) * 3 // 4:]
        print(f"pointing error: final {err[-1]:.4f} deg at step {steps[-1]}, max {err.max():.3f} deg, "
              f"last quarter rms {math.sqrt(float(np.mean(last ** 2))):.4f} deg")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
