"""``motplan export --format ros|rosbag`` and the CSV's time grid, digits and final row.

References: the message layout is rosbags' own copy of the ROS 2 message definitions
(``get_typestore(Stores.ROS2_HUMBLE)`` and Jazzy's; no ROS installation needed); the
YAML is read back with PyYAML (``yaml.safe_load``, the parser the ROS 2 command line
uses) and the bag with rosbags' reader and deserializer; every number is compared with
the record's motion (:func:`symbolic.trajectory.motion_from_record`) and its torques
(:func:`symbolic.numeric.physics_np`) at the ticks, written out by hand
(``k / rate``). The run folders are :func:`fake_run.make_run`'s, with a duration that
is not on the controller's grid (14.0123456789 s), so that the last tick differs from T.
"""
from __future__ import annotations

import json
import re

import numpy as np
import pytest
import yaml
from fake_run import make_run, small_task

from motplan.export import export_trajectory, select_member, select_solution
from motplan.record import load_run
from motplan.ticks import controller_ticks, number_text
from motplan.ros import DEFAULT_TOPIC, LAYOUT, MESSAGE
from symbolic.numeric import physics_np
from symbolic.trajectory import Parameterisation, motion_from_record

T_ODD = 14.0123456789  # slow and smooth (feasible), and not a multiple of any tick used here


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    task = small_task()
    x = Parameterisation.from_task(task).straight_line(T_ODD)
    return make_run(tmp_path_factory.mktemp("ros"), task, algorithms=("nsga2",),
                    xs={"nsga2": x[None]})


@pytest.fixture(scope="module")
def record(run):
    return load_run(run)


def _expected(record, rate, which="refined"):
    """The ticks k / rate up to the first at or after T, and the motion and torques of
    the chosen record there (the last tick: the state at T)."""
    sel = select_solution(record, "nsga2", which)
    rec = sel.trajectory.to_json()
    T = rec["duration"]
    K = int(np.ceil(T * rate))
    t = np.arange(K + 1) / rate
    te = np.minimum(t, T)
    m = physics_np(record.task, rec, te)
    return t, T, m, rec


# ---------------------------------------------------------------------- layout
def _msg_type(node, name=None):
    """A rosbags field definition in .msg notation (``float64[]``, ``std_msgs/msg/Header``)."""
    try:
        from rosbags.interfaces import Nodetype  # rosbags >= 0.11.x
    except ImportError:
        from rosbags.typesys.msg import Nodetype
    kind, arg = node
    if kind == Nodetype.BASE:
        return arg[0]
    if kind == Nodetype.NAME:
        return arg
    if kind == Nodetype.SEQUENCE:
        return _msg_type(arg[0]) + "[]"
    raise AssertionError(f"unexpected field kind {kind} of {name}")


@pytest.mark.parametrize("store", ["ROS2_HUMBLE", "ROS2_JAZZY"])
def test_the_message_layout_is_ros2s(store):
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(getattr(Stores, store))
    for typename, fields in LAYOUT.items():
        consts, defs = ts.fielddefs[typename]
        assert tuple((n, _msg_type(d, n)) for n, d in defs) == fields, typename
    # every message type the layout refers to is in it
    refs = {k.removesuffix("[]") for f in LAYOUT.values() for _, k in f}
    assert {r for r in refs if "/" in r} <= set(LAYOUT) and MESSAGE in LAYOUT


# ---------------------------------------------------------------------- YAML
def test_yaml_reads_back_as_the_motion(run, record, tmp_path):
    ex = export_trajectory(run, tmp_path / "t.yaml", "nsga2", format="ros")
    assert (ex.format, ex.rate, ex.label) == ("ros", 100.0, "nsga2 refined")
    text = ex.path.read_text()
    msg = yaml.safe_load(text)
    # the field names in the message's order, at every level
    assert list(msg) == [n for n, _ in LAYOUT[MESSAGE]]
    assert msg["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    assert msg["joint_names"] == list(record.task.robot.joint_names) == \
        [f"joint{j}" for j in range(1, 7)]  # the paper's PUMA 560 is a DH table: no names
    t, T, m, _ = _expected(record, 100.0)
    assert len(msg["points"]) == ex.n_rows == len(t)
    point_fields = [n for n, _ in LAYOUT["trajectory_msgs/msg/JointTrajectoryPoint"]]
    for k, p in enumerate(msg["points"]):
        assert list(p) == point_fields
        d = p["time_from_start"]
        assert list(d) == ["sec", "nanosec"] and d["sec"] * 10**9 + d["nanosec"] == k * 10**7
        for key in ("positions", "velocities", "accelerations", "effort"):
            assert len(p[key]) == 6 and all(type(v) is float for v in p[key]), (k, key)
    P = {key: np.array([p[key] for p in msg["points"]])
         for key in ("positions", "velocities", "accelerations", "effort")}
    for key, ref in (("positions", "q"), ("velocities", "qd"), ("accelerations", "qdd"),
                     ("effort", "tau")):
        np.testing.assert_allclose(P[key], m[ref], rtol=0, atol=1e-9, err_msg=key)
    # the final state at the first tick after T, exactly: the goal, at rest
    assert t[-2] < T < t[-1] < T + 0.01
    np.testing.assert_allclose(P["positions"][-1], record.task.goal, rtol=0, atol=1e-12)
    assert np.all(P["velocities"][[0, -1]] == 0) and np.all(P["accelerations"][[0, -1]] == 0)
    # the torques at rest hold the arm against gravity: not zero
    assert np.abs(P["effort"][-1]).max() > 1.0
    assert text.startswith(f"# {MESSAGE}: nsga2 refined of ")


def test_yaml_floats_are_yaml_floats_and_names_stay_strings(run, record, tmp_path, monkeypatch):
    from motplan import ros
    msg = ros.trajectory_message(["yes", "1", "a: b", "null"], [0, 5], [[1e-5, -2.5e-7, 1e16, 0.1]] * 2,
                                 [[0.0] * 4] * 2, [[-0.0] * 4] * 2, [[3.0] * 4] * 2)
    back = yaml.safe_load(ros.message_yaml(msg))
    assert back["joint_names"] == ["yes", "1", "a: b", "null"]
    assert back["points"][0]["positions"] == [1e-5, -2.5e-7, 1e16, 0.1]
    assert all(type(v) is float for p in back["points"] for v in p["positions"] + p["velocities"])
    assert back == msg


def test_ros_default_name_and_digits(run, record):
    ex = export_trajectory(run, algorithm="nsga2", which="pick", format="ros", digits=6)
    try:
        assert ex.path == run / "trajectory_nsga2_pick.yaml"
        msg = yaml.safe_load(ex.path.read_text())
        _, _, m, _ = _expected(record, 100.0, "pick")
        q = np.array([p["positions"] for p in msg["points"]])
        np.testing.assert_array_equal(q, np.vectorize(lambda v: float(f"{v:.6g}"))(m["q"]))
    finally:
        ex.path.unlink()


# ---------------------------------------------------------------------- bag
def _read_bag(path):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(path) as reader:
        conns = list(reader.connections)
        msgs = [(c.topic, c.msgtype, t, ts.deserialize_cdr(raw, c.msgtype))
                for c, t, raw in reader.messages()]
    return conns, msgs


@pytest.mark.parametrize("storage, topic", [("sqlite3", None), ("mcap", "/arm/trajectory")])
def test_bag_holds_the_one_message(run, record, tmp_path, storage, topic):
    yml = export_trajectory(run, tmp_path / "t.yaml", "nsga2", format="ros")
    ex = export_trajectory(run, tmp_path / "bag", "nsga2", format="rosbag", topic=topic,
                           storage=storage)
    assert ex.path == tmp_path / "bag" and ex.path.is_dir()
    meta = yaml.safe_load((ex.path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 8 and meta["storage_identifier"] == storage
    assert meta["message_count"] == 1
    conns, msgs = _read_bag(ex.path)
    (topic_, msgtype, stamp, m), = msgs
    assert (topic_, msgtype, stamp) == (topic or DEFAULT_TOPIC, MESSAGE, 0) and len(conns) == 1
    assert list(m.joint_names) == list(record.task.robot.joint_names)
    assert (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id) == (0, 0, "")
    # the same message as the YAML, number for number
    y = yaml.safe_load(yml.path.read_text())
    assert len(m.points) == len(y["points"]) == ex.n_rows
    for p, q in zip(m.points, y["points"]):
        for key in ("positions", "velocities", "accelerations", "effort"):
            assert getattr(p, key).tolist() == q[key], key
        assert (p.time_from_start.sec, p.time_from_start.nanosec) == \
            (q["time_from_start"]["sec"], q["time_from_start"]["nanosec"])
    t, T, ph, _ = _expected(record, 100.0)
    np.testing.assert_allclose(np.array([p.positions for p in m.points]), ph["q"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array([p.effort for p in m.points]), ph["tau"], rtol=0, atol=1e-9)
    # an existing folder is not overwritten: refused before anything is done
    with pytest.raises(ValueError, match=r"bag: exists \(a bag is not overwritten"):
        export_trajectory(run, tmp_path / "bag", "nsga2", format="rosbag")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag", "t.yaml"]  # no temporary left


def test_bad_format_topic_and_digits_are_named(run, tmp_path):
    for kw, msg in (({"format": "json"}, "format: expected one of csv, ros, rosbag, got 'json'"),
                    ({"digits": 0}, "digits: must be a whole number from 1 to 17, got 0"),
                    ({"digits": 18}, "digits: must be a whole number from 1 to 17, got 18"),
                    ({"format": "rosbag", "topic": "a//b"}, "topic: expected a ROS 2 topic name"),
                    ({"format": "rosbag", "topic": "/9lives"}, "topic: expected a ROS 2 topic name"),
                    ({"format": "rosbag", "storage": "db3"}, "storage: expected one of sqlite3, mcap"),
                    ({"topic": "/x"}, "topic: only a bag has one")):
        with pytest.raises(ValueError) as exc:
            export_trajectory(run, tmp_path / "x", **kw)
        assert str(exc.value).startswith(msg), (kw, str(exc.value))
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------- CSV
def _csv(path):
    lines = path.read_text().splitlines()
    return lines[0], [line.split(",") for line in lines[1:]]


def test_csv_ticks_uniform_and_the_final_state_exact(run, record, tmp_path):
    ex = export_trajectory(run, tmp_path / "t.csv", "nsga2")
    head, rows = _csv(ex.path)
    assert head == "t," + ",".join(f"{k}{j}" for k in ("q", "qd", "qdd") for j in range(1, 7))
    t, T, m, rec = _expected(record, 1000.0)
    assert len(rows) == ex.n_rows == len(t) == int(np.ceil(T_ODD * 1000)) + 1
    # t = k / 1000 written with the three decimals the tick needs: 0.000, 0.001, ...
    assert [r[0] for r in rows] == [f"{k // 1000}.{k % 1000:03d}" for k in range(len(rows))]
    data = np.array(rows, float)
    assert np.array_equal(data[:, 0], t)
    # 17 digits: each number reads back as the motion's float64, in its shortest text
    for k, ref in ((slice(1, 7), m["q"]), (slice(7, 13), m["qd"]), (slice(13, 19), m["qdd"])):
        ref = np.where(np.abs(ref) < 1e-12, 0.0, ref)
        np.testing.assert_array_equal(data[:, k], ref)
    assert rows[1][1] == repr(float(m["q"][1, 0]))  # numpy 2 reprs np.float64(...)
    # the last row: the rest state at the goal, at the first tick after T
    assert t[-2] < T < t[-1] < T + 1e-3 and rows[-1][0] == f"{t[-1]:.3f}"
    np.testing.assert_array_equal(data[-1, 1:7], motion_from_record(rec, [T])["q"][0])
    np.testing.assert_allclose(data[-1, 1:7], record.task.goal, rtol=0, atol=1e-12)
    assert np.all(data[-1, 7:] == 0.0)


@pytest.mark.parametrize("rate, decimals", [(100.0, 2), (400.0, 4), (8.0, 3), (0.5, 1), (7.0, 9)])
def test_csv_time_decimals(run, tmp_path, rate, decimals):
    ex = export_trajectory(run, tmp_path / "t.csv", "nsga2", rate=rate)
    _, rows = _csv(ex.path)
    texts = [r[0] for r in rows]
    assert all(re.fullmatch(rf"\d+\.\d{{{decimals}}}", s) for s in texts), texts[:3]
    # the ticks, nanosecond-exact (7 Hz: each k / 7 rounded to the nanosecond)
    ns = [round(k * 10**9 / rate) for k in range(len(texts))]
    assert [int(s.replace(".", "")) * 10 ** (9 - decimals) for s in texts] == ns
    assert controller_ticks(T_ODD, rate).texts() == texts
    assert float(texts[-2]) < T_ODD <= float(texts[-1])


def test_csv_digits(run, record, tmp_path):
    full = np.loadtxt(export_trajectory(run, tmp_path / "a.csv", "nsga2").path, delimiter=",",
                      skiprows=1)
    ex = export_trajectory(run, tmp_path / "b.csv", "nsga2", digits=4)
    _, rows = _csv(ex.path)
    for r, ref in zip(rows, full):
        assert r[0] == f"{ref[0]:.3f}"  # the times are the ticks, whatever the digits
        for s, v in zip(r[1:], ref[1:]):
            mant = s.lstrip("-").split("e")[0].replace(".", "").lstrip("0").rstrip("0")
            assert len(mant) <= 4 and float(s) == float(f"{v:.4g}"), (s, v)
    assert number_text(0.1) == "0.1" and number_text(-0.0) == "0.0"
    assert number_text(3.14159, 3) == "3.14" and number_text(1e-5, 2) == "1e-05"


def test_controller_ticks_by_hand():
    # on the grid: the last tick is T
    assert controller_ticks(0.5, 4.0).t.tolist() == [0.0, 0.25, 0.5]
    # off the grid: the first tick after T (the final state is written there)
    assert controller_ticks(0.6, 4.0).t.tolist() == [0.0, 0.25, 0.5, 0.75]
    # a hair (1e-9 of a tick) off a tick is on it
    assert controller_ticks(1.0 - 1e-12, 2.0).t.tolist() == [0.0, 0.5, 1.0]
    assert controller_ticks(1.0 + 1e-13, 2.0).t.tolist() == [0.0, 0.5, 1.0]
    # the final state's evaluation time is T itself
    assert controller_ticks(0.6, 4.0).eval_times.tolist() == [0.0, 0.25, 0.5, 0.6]
    assert controller_ticks(1.0 + 1e-13, 2.0).eval_times[-1] == 1.0 + 1e-13
    with pytest.raises(ValueError, match="at most 1e9 Hz"):
        controller_ticks(1.0, 2e9)


# ---------------------------------------------------------------------- why
def test_the_selection_says_what_it_is_and_why(run, record, tmp_path):
    sel = select_solution(record, "nsga2", "refined")
    assert sel.why() == "the refined fuzzy pick, certified feasible at every instant"
    assert select_solution(record, "nsga2", "pick").why() == \
        "the fuzzy pick, certified feasible at every instant"
    res = json.loads((run / "result.json").read_text())
    res["algorithms"]["nsga2"]["refined"] = None
    res["complete"] = False
    other = tmp_path / "r"
    other.mkdir()
    (other / "result.json").write_text(json.dumps(res))
    sel = select_solution(load_run(other), "nsga2", "refined")
    assert (sel.label, sel.why()) == ("nsga2 pick", "the fuzzy pick, certified feasible at every "
                                      "instant; the run has no refinement; the run is marked "
                                      "incomplete")
    sel = select_member(record, "nsga2:0")
    assert (sel.label, sel.why()) == ("nsga2:0 member", "front member nsga2:0, within its limits "
                                      "by its front's record; it has not been refined (motplan "
                                      "refine RUN --member nsga2:0)")
    assert select_member(record, "nsga2:0", "pick").why() == \
        "front member nsga2:0, within its limits by its front's record"


# ---------------------------------------------------------------------- command line
def test_cli_exports_ros_and_says_why(cli, run, tmp_path):
    out = tmp_path / "t.yaml"
    proc = cli.run("export", run, "--format", "ros", "--out", out)
    cli.assert_ok(proc)
    assert proc.stdout == f"{out}\n"
    assert proc.stderr == ("motplan: exporting nsga2 refined (the refined fuzzy pick, certified "
                           "feasible at every instant)\n")
    assert len(yaml.safe_load(out.read_text())["points"]) == int(np.ceil(T_ODD * 100)) + 1
    proc = cli.run("export", run, "--format", "rosbag", "--out", tmp_path / "b", "--topic",
                   "/r1/traj", "--storage", "mcap", "--digits", "9")
    cli.assert_ok(proc)
    conns, msgs = _read_bag(tmp_path / "b")
    assert [c.topic for c in conns] == ["/r1/traj"] and len(msgs) == 1


@pytest.mark.parametrize("args, fragment", [
    (["--format", "json"], "argument --format: invalid choice: 'json'"),
    (["--digits", "0"], "argument --digits: must be a whole number from 1 to 17, got 0"),
    (["--digits", "18"], "argument --digits: must be a whole number from 1 to 17, got 18"),
    (["--digits", "x"], "argument --digits: must be a whole number from 1 to 17, got x"),
    (["--storage", "db3"], "argument --storage: invalid choice: 'db3'"),
])
def test_cli_bad_option_values(cli, run, tmp_path, args, fragment):
    proc = cli.run("export", run, "--out", tmp_path / "x", *args)
    assert proc.returncode == 2 and proc.stdout == "", cli.describe(proc)
    assert proc.stderr.startswith("usage: motplan export "), cli.describe(proc)
    last = proc.stderr.splitlines()[-1]
    assert last.startswith("motplan export: error: ") and fragment in last, last
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, fragment", [
    (["--topic", "/x"], "--topic: only a bag has one (--format rosbag, not csv)"),
    (["--format", "ros", "--storage", "mcap"], "--storage: only a bag has one (--format rosbag, not ros)"),
    (["--format", "rosbag", "--topic", "a b"], "--topic: expected a ROS 2 topic name"),
])
def test_cli_options_that_do_not_fit_are_bad_input(cli, run, tmp_path, args, fragment):
    cli.assert_user_error(cli.run("export", run, "--out", tmp_path / "x", *args), fragment)
    assert list(tmp_path.iterdir()) == []
