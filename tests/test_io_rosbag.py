"""Tests for skcontact.io._rosbag: Gazebo contact messages read from ROS 1 and ROS 2 bags.

Bags are written with rosbags' own writers (registering the Gazebo message definitions), then
read back and compared with the values that were written.
"""

import sqlite3
import sys

import numpy as np
import pytest

pytest.importorskip("rosbags")

from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from skcontact.io import GAZEBO_MSG_DEFINITIONS, read_rosbag_contacts

TOPIC = "/gripper/bumper"
MSGTYPE = "gazebo_msgs/msg/ContactsState"
FORMATS = ["ros1", "ros2-sqlite3", "ros2-mcap", "ros2-mcap-file"]


def _typestore(ros1):
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    types = {}
    for name, text in GAZEBO_MSG_DEFINITIONS.items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


def _make_messages(seed=0, n_messages=7, t0_ns=5_000_000_000, dt_ns=30_000_000):
    """Random Gazebo-like contents: list of dicts with plain arrays (the expected values)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n_messages):
        states = []
        for s in range(int(rng.integers(0, 3))):  # 0, 1 or 2 ContactState entries
            n = int(rng.integers(0, 4))
            states.append(
                {
                    "c1": f"hand::finger{s}::collision",
                    "c2": "object::link::collision" if s == 0 else "table::link::collision",
                    "pos": rng.normal(size=(n, 3)),
                    "nrm": rng.normal(size=(n, 3)),
                    "force": rng.normal(size=(n, 3)),
                    "torque": rng.normal(size=(n, 3)),
                }
            )
        t = t0_ns + k * dt_ns
        out.append({"stamp_ns": t, "bag_ns": t + 500_000_000, "frame": "world", "states": states})
    return out


def _msg(store, item, ros1):
    T = store.types
    V, W = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Wrench"]

    def vec(a):
        return V(x=float(a[0]), y=float(a[1]), z=float(a[2]))

    states = []
    for st in item["states"]:
        wrenches = [W(force=vec(f), torque=vec(t)) for f, t in zip(st["force"], st["torque"])]
        total = W(force=vec(st["force"].sum(0)), torque=vec(st["torque"].sum(0)))
        states.append(
            T["gazebo_msgs/msg/ContactState"](
                info="",
                collision1_name=st["c1"],
                collision2_name=st["c2"],
                wrenches=wrenches,
                total_wrench=total,
                contact_positions=[vec(p) for p in st["pos"]],
                contact_normals=[vec(p) for p in st["nrm"]],
                depths=np.zeros(len(st["pos"])),
            )
        )
    sec, nsec = divmod(item["stamp_ns"], 1_000_000_000)
    stamp = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)
    header = T["std_msgs/msg/Header"](
        **({"seq": 0} if ros1 else {}), stamp=stamp, frame_id=item["frame"]
    )
    return T[MSGTYPE](header=header, states=states)


def write_bag(tmp_path, fmt, items, *, topic=TOPIC, extra_topic=True):
    ros1 = fmt == "ros1"
    store = _typestore(ros1)
    if ros1:
        path = tmp_path / "contacts.bag"
        writer = Writer1(path)
    else:
        path = tmp_path / "contacts_ros2"
        plugin = StoragePlugin.SQLITE3 if fmt == "ros2-sqlite3" else StoragePlugin.MCAP
        writer = Writer2(path, version=9, storage_plugin=plugin)
    with writer:
        conn = writer.add_connection(topic, MSGTYPE, typestore=store)
        if extra_topic:
            other = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
        for item in items:
            msg = _msg(store, item, ros1)
            raw = store.serialize_ros1(msg, MSGTYPE) if ros1 else store.serialize_cdr(msg, MSGTYPE)
            writer.write(conn, item["bag_ns"], raw)
            if extra_topic:
                s = store.types["std_msgs/msg/String"](data="hi")
                raw = (
                    store.serialize_ros1(s, s.__msgtype__)
                    if ros1
                    else store.serialize_cdr(s, s.__msgtype__)
                )
                writer.write(other, item["bag_ns"], raw)
    if fmt == "ros2-mcap-file":
        path = next(path.glob("*.mcap"))
    return path


def _expected(items, forces=False, torques=False, collision=None):
    sets = []
    for item in items:
        blocks = [np.empty((0, 6 + 3 * forces + 3 * torques))]
        for st in item["states"]:
            if collision is not None and collision not in st["c1"] + "|" + st["c2"]:
                continue
            cols = [st["pos"], st["nrm"]]
            cols += [st["force"]] if forces else []
            cols += [st["torque"]] if torques else []
            blocks.append(np.hstack(cols))
        sets.append(np.concatenate(blocks))
    return sets


def _assert_sets_equal(X, sets):
    assert len(X) == len(sets)
    for i, (got, want) in enumerate(zip(X, sets)):
        assert got.shape == want.shape, i
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("fmt", FORMATS)
def test_round_trip_per_message(tmp_path, fmt):
    items = _make_messages(seed=1)
    assert any(not it["states"] for it in items)  # includes messages without contacts
    path = write_bag(tmp_path, fmt, items)
    X = read_rosbag_contacts(path, TOPIC, forces=True, torques=True)
    assert X.n_features == 12
    _assert_sets_equal(X, _expected(items, forces=True, torques=True))
    np.testing.assert_array_equal(X.metadata["stamp"], [it["stamp_ns"] / 1e9 for it in items])
    np.testing.assert_array_equal(X.metadata["n_messages"], np.ones(len(items)))
    assert X.metadata["frame_id"].tolist() == ["world"] * len(items)
    assert X.metadata["frame_id"].dtype.kind == "U"
    for forces, torques, width in [(False, False, 6), (True, False, 9), (False, True, 9)]:
        Y = read_rosbag_contacts(path, TOPIC, forces=forces, torques=torques)
        assert Y.n_features == width
        _assert_sets_equal(Y, _expected(items, forces=forces, torques=torques))


@pytest.mark.parametrize("fmt", ["ros1", "ros2-mcap"])
def test_clock_start_stop_and_collision_filter(tmp_path, fmt):
    items = _make_messages(seed=2, n_messages=6)
    path = write_bag(tmp_path, fmt, items)
    X = read_rosbag_contacts(path, TOPIC, clock="bag")
    np.testing.assert_array_equal(X.metadata["stamp"], [it["bag_ns"] / 1e9 for it in items])
    # Header times are 5.00, 5.03, ..., 5.15 s; keep [5.03, 5.12).
    Y = read_rosbag_contacts(path, TOPIC, start=5.03, stop=5.12)
    kept = [it for it in items if 5_030_000_000 <= it["stamp_ns"] < 5_120_000_000]
    assert len(kept) == 3
    _assert_sets_equal(Y, _expected(kept))
    Z = read_rosbag_contacts(path, TOPIC, collision="object::")
    _assert_sets_equal(Z, _expected(items, collision="object::"))


def _reference_windows(items, window_ns):
    t0 = min(it["stamp_ns"] for it in items)
    groups = {}
    for it in items:
        k = 0
        while t0 + (k + 1) * window_ns <= it["stamp_ns"]:  # brute-force window search
            k += 1
        groups.setdefault(k, []).append(it)
    return [(t0 + k * window_ns, groups[k]) for k in sorted(groups)]


@pytest.mark.parametrize("fmt", ["ros1", "ros2-sqlite3"])
@pytest.mark.parametrize("window", [0.1, 0.03, 0.25])
def test_windowing_against_brute_force(tmp_path, fmt, window):
    items = _make_messages(seed=3, n_messages=12, dt_ns=30_000_000)
    # A gap: shift the last three messages by one second (windows without messages vanish).
    for it in items[-3:]:
        it["stamp_ns"] += 1_000_000_000
    path = write_bag(tmp_path, fmt, items)
    X = read_rosbag_contacts(path, TOPIC, window=window, forces=True)
    ref = _reference_windows(items, round(window * 1e9))
    assert len(X) == len(ref)
    for i, (start_ns, members) in enumerate(ref):
        want = np.concatenate(_expected(members, forces=True))
        np.testing.assert_array_equal(X[i], want)
        assert X.metadata["stamp"][i] == start_ns / 1e9
        assert X.metadata["n_messages"][i] == len(members)
    assert X.metadata["n_messages"].sum() == len(items)


def test_window_mixing_frames_is_refused(tmp_path):
    items = _make_messages(seed=4, n_messages=4)
    items[1]["frame"] = "base_link"
    path = write_bag(tmp_path, "ros1", items)
    X = read_rosbag_contacts(path, TOPIC)
    assert X.metadata["frame_id"].tolist() == ["world", "base_link", "world", "world"]
    with pytest.raises(ValueError, match=r"mixes coordinate frames \['base_link', 'world'\]"):
        read_rosbag_contacts(path, TOPIC, window=1.0)


@pytest.mark.parametrize("fmt", ["ros1", "ros2-mcap"])
def test_topic_without_messages_and_wrong_topic_or_type(tmp_path, fmt):
    path = write_bag(tmp_path, fmt, _make_messages(n_messages=2))
    with pytest.raises(ValueError, match=r"no topic '/nope'; topics: \['/chatter', '/gripper"):
        read_rosbag_contacts(path, "/nope")
    with pytest.raises(ValueError, match="carries.*std_msgs/msg/String"):
        read_rosbag_contacts(path, "/chatter")
    with pytest.raises(ValueError, match="pass extract"):
        read_rosbag_contacts(path, "/chatter", msgtype="std_msgs/String")
    (tmp_path / "empty").mkdir()
    empty = write_bag(tmp_path / "empty", fmt, [], extra_topic=False)
    X = read_rosbag_contacts(empty, TOPIC, forces=True)
    assert len(X) == 0 and X.n_features == 9
    assert set(X.metadata) == {"stamp", "n_messages", "frame_id"}


def test_extract_callable_for_other_message_types(tmp_path):
    items = _make_messages(seed=5, n_messages=3)
    path = write_bag(tmp_path, "ros1", items)
    X = read_rosbag_contacts(
        path,
        "/chatter",
        msgtype="std_msgs/String",
        extract=lambda m: [[len(m.data), 0.0]],
        clock="bag",
    )
    assert X.n_features == 2 and X.counts.tolist() == [1, 1, 1]
    np.testing.assert_array_equal(X.points, [[2.0, 0.0]] * 3)
    with pytest.raises(ValueError, match="message has no header; use clock='bag'"):
        read_rosbag_contacts(path, "/chatter", msgtype="std_msgs/String", extract=lambda m: [])
    with pytest.raises(ValueError, match=r"extract returned shape \(2,\)"):
        read_rosbag_contacts(
            path, "/chatter", msgtype="std_msgs/String", extract=lambda m: [1, 2], clock="bag"
        )


def test_inconsistent_message_names_message_and_state(tmp_path):
    items = _make_messages(seed=6, n_messages=3)
    items[2]["states"] = [
        {
            "c1": "a",
            "c2": "b",
            "pos": np.ones((2, 3)),
            "nrm": np.ones((1, 3)),
            "force": np.ones((2, 3)),
            "torque": np.ones((2, 3)),
        }
    ]
    path = write_bag(tmp_path, "ros1", items)
    with pytest.raises(ValueError, match="message 2, state 0: 2 contact_positions but 1"):
        read_rosbag_contacts(path, TOPIC)


def test_bag_without_embedded_definitions_uses_builtin_gazebo_types(tmp_path):
    """A ROS 2 bag without message definitions (as written before Iron) still decodes."""
    items = _make_messages(seed=7, n_messages=4)
    path = write_bag(tmp_path, "ros2-sqlite3", items, extra_topic=False)
    db = next(path.glob("*.db3"))
    with sqlite3.connect(db) as con:
        assert con.execute("DELETE FROM message_definitions").rowcount > 0
    con.close()
    from rosbags.highlevel import AnyReader, AnyReaderError

    with pytest.raises(AnyReaderError, match="no type definitions"):  # really none left
        with AnyReader([path]):
            pass
    _assert_sets_equal(read_rosbag_contacts(path, TOPIC, forces=True), _expected(items, True))


# ---------------------------------------------------------------- malformed input
@pytest.mark.parametrize("fmt", ["ros1", "ros2-mcap-file", "ros2-sqlite3"])
@pytest.mark.parametrize("keep", [0.0, 0.2, 0.5, 0.8, 0.97])
def test_truncated_bag_gives_clear_value_error(tmp_path, fmt, keep):
    items = _make_messages(seed=8, n_messages=40)
    path = write_bag(tmp_path, fmt, items)
    target = next(path.glob("*.db3")) if path.is_dir() else path
    data = target.read_bytes()
    target.write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(ValueError, match=r"Cannot read ROS bag .*contacts") as info:
        read_rosbag_contacts(path, TOPIC)
    assert "truncated" in str(info.value)


@pytest.mark.parametrize("name", ["garbage.bag", "garbage.mcap", "garbage.db3"])
def test_garbage_file_gives_clear_value_error(tmp_path, name):
    path = tmp_path / name
    path.write_bytes(np.random.default_rng(0).bytes(4096))
    with pytest.raises(ValueError, match=rf"Cannot read ROS bag '.*{name}'"):
        read_rosbag_contacts(path, TOPIC)


def test_broken_ros2_folder_and_missing_path(tmp_path):
    path = write_bag(tmp_path, "ros2-sqlite3", _make_messages(n_messages=2))
    (path / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
    with pytest.raises(ValueError, match="Cannot read ROS bag"):
        read_rosbag_contacts(path, TOPIC)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        read_rosbag_contacts(tmp_path / "missing.bag", TOPIC)
    with pytest.raises(ValueError, match="window must be a positive"):
        read_rosbag_contacts(path, TOPIC, window=0)
    with pytest.raises(ValueError, match="clock must be"):
        read_rosbag_contacts(path, TOPIC, clock="wall")


def test_missing_rosbags_names_the_extra(monkeypatch):
    from skcontact.io import _rosbag

    monkeypatch.setitem(sys.modules, "rosbags.highlevel", None)
    with pytest.raises(ImportError, match=r"skcontact\[ros\]"):
        _rosbag._import_rosbags()


def _mcap_with_crcs(tmp_path):
    """An MCAP bag with its data-section and summary CRC-32 filled in (rosbags writes 0)."""
    import struct
    import zlib

    items = _make_messages(seed=11, n_messages=12)
    path = write_bag(tmp_path, "ros2-mcap-file", items)
    data = bytearray(path.read_bytes())
    footer_at = len(data) - 8 - 29
    summary_start = struct.unpack_from("<Q", data, footer_at + 9)[0]
    data_end_at = (summary_start or footer_at) - 13
    assert data[data_end_at] == 0x0F
    struct.pack_into("<I", data, data_end_at + 9, zlib.crc32(bytes(data[:data_end_at])))
    if summary_start:
        crc = zlib.crc32(bytes(data[summary_start : footer_at + 25]))
        struct.pack_into("<I", data, footer_at + 25, crc)
    path.write_bytes(bytes(data))
    return items, path, data_end_at, summary_start


def test_mcap_checksums_are_verified(tmp_path):
    items, path, data_end_at, summary_start = _mcap_with_crcs(tmp_path)
    _assert_sets_equal(read_rosbag_contacts(path, TOPIC), _expected(items))  # valid CRCs pass
    good = path.read_bytes()
    flipped = bytearray(good)
    flipped[data_end_at // 2] ^= 0x01  # one bit inside the data section
    path.write_bytes(bytes(flipped))
    with pytest.raises(ValueError, match=r"Cannot read ROS bag .*data-section CRC-32"):
        read_rosbag_contacts(path, TOPIC)
    if summary_start:
        flipped = bytearray(good)
        flipped[summary_start + 3] ^= 0x01
        path.write_bytes(bytes(flipped))
        with pytest.raises(ValueError, match="summary CRC-32"):
            read_rosbag_contacts(path, TOPIC)
