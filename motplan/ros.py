"""A sampled motion as a ROS 2 ``trajectory_msgs/msg/JointTrajectory``: YAML and a bag.

:func:`trajectory_message` builds the message as nested dicts in the field order of
:data:`LAYOUT` (the ROS 2 message definitions, checked against the definitions rosbags
ships in ``tests/motplan/test_export_ros.py``); :func:`message_yaml` writes it as one
YAML document in the layout ``ros2 topic echo`` prints and ``ros2 topic pub`` or a
controller's YAML loader reads::

    header:
      stamp: {sec: 0, nanosec: 0}
      frame_id: ""
    joint_names: ["shoulder_pan_joint", ...]
    points:
      - positions: [...]          # rad
        velocities: [...]         # rad/s
        accelerations: [...]      # rad/s^2
        effort: [...]             # N m, the inverse dynamics of the motion
        time_from_start: {sec: 0, nanosec: 10000000}

``header.stamp`` is zero: a ``joint_trajectory_controller`` starts a trajectory stamped
zero on receipt. Every float is written with a decimal point and a signed exponent
(``1.0e-05``), the form PyYAML (YAML 1.1, which the ROS 2 tools use) reads as a float
and not as a string. Joint names are double-quoted (JSON strings are YAML
double-quoted scalars), so a name such as ``yes`` or ``1`` stays a string.

:func:`write_bag` writes the same message into a ROS 2 bag with the pure-Python
``rosbags`` package (no ROS installation needed), one message at bag time 0 on one
topic. Storage ``sqlite3`` by default: it is the storage Humble reads out of the box
(Humble's default plugin; its MCAP plugin is a separate package) and Jazzy ships it
beside MCAP, its default since Iron; ``mcap`` is there for Jazzy and Foxglove users.
The bag metadata is version 8, the oldest rosbags writes, whose QoS profiles are the
YAML string Humble's reader expects (version 9 changed them to a list).
"""
from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np

MESSAGE = "trajectory_msgs/msg/JointTrajectory"
DEFAULT_TOPIC = "/joint_trajectory"
STORAGES = ("sqlite3", "mcap")
BAG_VERSION = 8

# the ROS 2 definitions of the message and the types it holds: (field, type) in order,
# types as in a .msg file ("float64[]" an unbounded sequence)
LAYOUT = {
    "trajectory_msgs/msg/JointTrajectory": (
        ("header", "std_msgs/msg/Header"), ("joint_names", "string[]"),
        ("points", "trajectory_msgs/msg/JointTrajectoryPoint[]")),
    "trajectory_msgs/msg/JointTrajectoryPoint": (
        ("positions", "float64[]"), ("velocities", "float64[]"),
        ("accelerations", "float64[]"), ("effort", "float64[]"),
        ("time_from_start", "builtin_interfaces/msg/Duration")),
    "std_msgs/msg/Header": (("stamp", "builtin_interfaces/msg/Time"), ("frame_id", "string")),
    "builtin_interfaces/msg/Time": (("sec", "int32"), ("nanosec", "uint32")),
    "builtin_interfaces/msg/Duration": (("sec", "int32"), ("nanosec", "uint32")),
}

_TOPIC = re.compile(r"^/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$")


def topic_problem(topic) -> str | None:
    """What is wrong with ``topic`` as a ROS 2 topic name (``/a/b_c``: tokens of letters,
    digits and underscores, not starting with a digit, separated by single slashes), or
    None when it is one."""
    if not isinstance(topic, str) or not _TOPIC.match(topic):
        return f"expected a ROS 2 topic name such as {DEFAULT_TOPIC}, got {topic!r}"
    return None


def check_topic(topic: str) -> str:
    """``topic``, absolute (a leading ``/`` added), or ValueError ``topic: ...``
    (:func:`topic_problem`)."""
    problem = topic_problem(topic)
    if problem:
        raise ValueError(f"topic: {problem}")
    return topic if topic.startswith("/") else "/" + topic


def duration(ns: int) -> dict:
    """``builtin_interfaces/msg/Duration`` of ``ns`` nanoseconds (>= 0)."""
    ns = int(ns)
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def trajectory_message(joint_names, ns, q, qd, qdd, tau, frame_id: str = "") -> dict:
    """The JointTrajectory of a sampled motion: ``ns`` (M,) the times from the start in
    integer nanoseconds, ``q, qd, qdd, tau`` (M, n). Nested dicts in :data:`LAYOUT`'s
    field order, float sequences as lists of Python floats."""
    rows = zip(np.asarray(q, float).tolist(), np.asarray(qd, float).tolist(),
               np.asarray(qdd, float).tolist(), np.asarray(tau, float).tolist(),
               (int(k) for k in ns))
    points = [{"positions": p, "velocities": v, "accelerations": a, "effort": e,
               "time_from_start": duration(k)} for p, v, a, e, k in rows]
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id},
            "joint_names": [str(s) for s in joint_names], "points": points}


# ---------------------------------------------------------------------- YAML
def yaml_float(text: str) -> str:
    """A Python float's text (``repr``) in the form YAML 1.1 reads as a float:
    ``1e-05`` -> ``1.0e-05`` (PyYAML reads a mantissa without a point as a string)."""
    if text in ("inf", "-inf", "nan"):
        return {"inf": ".inf", "-inf": "-.inf", "nan": ".nan"}[text]
    mant, e, exp = text.partition("e")
    if e and "." not in mant:
        return f"{mant}.0e{exp}"
    return text


def _scalar(kind: str, v, num) -> str:
    if kind == "string":
        return json.dumps(str(v), ensure_ascii=False)
    if kind in ("int32", "uint32"):
        return str(int(v))
    return yaml_float(num(float(v)))


def _block(typename: str, value: dict, indent: str, num) -> list:
    """The lines of message ``value`` of type ``typename``: short messages (no sequence
    of messages inside) in flow style on their field's line, the others as blocks."""
    lines = []
    for name, kind in LAYOUT[typename]:
        v = value[name]
        base, seq = kind.removesuffix("[]"), kind.endswith("[]")
        if base in LAYOUT and seq:
            lines.append(f"{indent}{name}:")
            for item in v:
                sub = _block(base, item, indent + "    ", num)
                lines.append(f"{indent}  - {sub[0].lstrip()}")
                lines.extend(sub[1:])
        elif base in LAYOUT and any(k.endswith("[]") for _, k in LAYOUT[base]):
            lines.append(f"{indent}{name}:")
            lines.extend(_block(base, v, indent + "  ", num))
        elif base in LAYOUT:
            lines.append(f"{indent}{name}: {_flow(base, v, num)}")
        elif seq:
            lines.append(f"{indent}{name}: [{', '.join(_scalar(base, x, num) for x in v)}]")
        else:
            lines.append(f"{indent}{name}: {_scalar(base, v, num)}")
    return lines


def _flow(typename: str, value: dict, num) -> str:
    parts = []
    for name, kind in LAYOUT[typename]:
        parts.append(f"{name}: " + (_flow(kind, value[name], num) if kind in LAYOUT
                                    else _scalar(kind, value[name], num)))
    return "{" + ", ".join(parts) + "}"


def message_yaml(msg: dict, number=repr, comment: str = "") -> str:
    """The JointTrajectory ``msg`` (:func:`trajectory_message`) as one YAML document;
    ``number(x)`` writes a float (default ``repr``: the shortest text that reads back as
    ``x``); ``comment``: a first line ``# comment``."""
    head = [f"# {line}" for line in comment.splitlines()]
    return "\n".join(head + _block(MESSAGE, msg, "", number)) + "\n"


# ---------------------------------------------------------------------- bag
def _typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_HUMBLE)


def ros_message(msg: dict, typestore=None, typename: str = MESSAGE):
    """The rosbags message object of the nested dict ``msg`` (float sequences as float64
    arrays, as rosbags' serializer wants them)."""
    ts = typestore or _typestore()
    fields = {}
    for name, kind in LAYOUT[typename]:
        base, seq = kind.removesuffix("[]"), kind.endswith("[]")
        v = msg[name]
        if base in LAYOUT:
            fields[name] = [ros_message(x, ts, base) for x in v] if seq else ros_message(v, ts, base)
        elif seq and base == "float64":
            fields[name] = np.asarray(v, dtype=np.float64)
        else:
            fields[name] = list(v) if seq else v
    return ts.types[typename](**fields)


def write_bag(path, msg: dict, topic: str = DEFAULT_TOPIC, storage: str = "sqlite3") -> Path:
    """Write the JointTrajectory ``msg`` as the one message on ``topic`` of a new ROS 2 bag
    folder ``path`` (bag time 0), written beside it under a temporary name and renamed,
    so that ``path`` is either absent or a whole bag. ``FileExistsError`` if ``path``
    exists (as ``ros2 bag record``, a bag is never overwritten)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    if storage not in STORAGES:
        raise ValueError(f"storage: expected one of {', '.join(STORAGES)}, got {storage!r}")
    topic = check_topic(topic)
    path = Path(path)
    if path.exists():
        raise FileExistsError(f"{path}: exists (a bag is not overwritten; remove it or give "
                              f"another --out)")
    path.parent.mkdir(parents=True, exist_ok=True)
    ts = _typestore()
    data = ts.serialize_cdr(ros_message(msg, ts), MESSAGE)
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}."))
    try:
        bag = tmp / path.name  # the storage file is named after the bag's folder
        with Writer(bag, version=BAG_VERSION,
                    storage_plugin=StoragePlugin[storage.upper()]) as writer:
            conn = writer.add_connection(topic, MESSAGE, typestore=ts)
            writer.write(conn, 0, data)
        os.rename(bag, path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return path
