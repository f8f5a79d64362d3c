"""Contacts from ROS 1 and ROS 2 bags (``pip install skcontact[ros]``).

Reads with the pure-Python `rosbags <https://gitlab.com/ternaris/rosbags>`_ package, so no ROS
installation is needed: ROS 1 ``.bag`` files (one or several split files), ROS 2 bag folders
(with ``metadata.yaml``) and bare ROS 2 storage files (``.db3`` SQLite3 or ``.mcap``).

Gazebo's ``gazebo_msgs/msg/ContactsState`` (published by the bumper plugin) is understood out of
the box; its definitions are registered when a bag does not embed them. Each message holds
``states[]`` of ``ContactState``; every state contributes its ``contact_positions[i]``,
``contact_normals[i]`` and ``wrenches[i]`` (force and torque at that contact). Values are
copied as published, in the frame named by ``header.frame_id`` (the plugin's ``frameName``).

Integrity
---------
What a corrupted bag can be caught by depends on what its format records:

* **MCAP** (``.mcap``): the data-section CRC-32 of the ``DataEnd`` record and the summary CRC
  of the footer are verified here before reading, and ``rosbags`` verifies each chunk's CRC and
  uncompressed size. Writers may leave these CRCs at 0 ("not computed"; ``rosbags`` itself
  does): such a file has only the record lengths to go by.
* **ROS 1** (``.bag``): the format stores record and chunk lengths (checked, so truncation is an
  error) but no checksum: a flipped byte inside a message payload reads as a different value.
* **ROS 2 SQLite3** (``.db3``): SQLite keeps page structure, not checksums of the rows: the
  same holds.

For untrusted or long-archived ROS 1 / SQLite3 bags, keep a checksum of the file beside it
(e.g. ``sha256sum``) or convert to MCAP with CRCs.
"""

from __future__ import annotations

import os
import struct
import zlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .._contact_sets import ContactSets
from .._optional import import_optional

__all__ = ["GAZEBO_MSG_DEFINITIONS", "read_rosbag_contacts"]

CONTACTS_STATE = "gazebo_msgs/msg/ContactsState"

#: Message definitions of Gazebo's contact messages (identical in ROS 1 and ROS 2).
GAZEBO_MSG_DEFINITIONS = {
    "gazebo_msgs/msg/ContactState": (
        "string info\n"
        "string collision1_name\n"
        "string collision2_name\n"
        "geometry_msgs/Wrench[] wrenches\n"
        "geometry_msgs/Wrench total_wrench\n"
        "geometry_msgs/Vector3[] contact_positions\n"
        "geometry_msgs/Vector3[] contact_normals\n"
        "float64[] depths\n"
    ),
    CONTACTS_STATE: "std_msgs/Header header\ngazebo_msgs/ContactState[] states\n",
}


def _import_rosbags():
    highlevel = import_optional("rosbags.highlevel", extra="ros", purpose="Reading ROS bags")
    typesys = import_optional("rosbags.typesys", extra="ros", purpose="Reading ROS bags")
    return highlevel.AnyReader, typesys.Stores, typesys.get_types_from_msg, typesys.get_typestore


_MCAP_MAGIC = b"\x89MCAP0\r\n"


def _crc32_of_range(handle, start, stop):
    handle.seek(start)
    crc, left = 0, stop - start
    while left > 0:
        block = handle.read(min(left, 1 << 20))
        if not block:
            raise ValueError("the file ends early")
        crc = zlib.crc32(block, crc)
        left -= len(block)
    return crc


def _verify_mcap_checksums(path, where):
    """Check the data-section and summary CRC-32 of an MCAP file (0 means not computed)."""
    try:
        with open(path, "rb") as handle:
            size = handle.seek(0, os.SEEK_END)
            footer_at = size - len(_MCAP_MAGIC) - 29  # opcode, length, 8 + 8 + 4 bytes
            if footer_at < len(_MCAP_MAGIC) + 13:
                return  # too short: rosbags reports what is wrong with it
            handle.seek(footer_at)
            record = handle.read(29 + len(_MCAP_MAGIC))
            if record[0] != 0x02 or record[29:] != _MCAP_MAGIC:
                return
            summary_start, _, summary_crc = struct.unpack_from("<QQI", record, 9)
            data_end_at = (summary_start or footer_at) - 13
            handle.seek(data_end_at)
            data_end = handle.read(13)
            if len(data_end) != 13 or data_end[0] != 0x0F:
                return  # no DataEnd record where the footer says: left to rosbags' checks
            (data_crc,) = struct.unpack_from("<I", data_end, 9)
            if data_crc and _crc32_of_range(handle, 0, data_end_at) != data_crc:
                raise ValueError("the data-section CRC-32 does not match: the file is corrupt")
            if summary_start and summary_crc:
                if _crc32_of_range(handle, summary_start, footer_at + 25) != summary_crc:
                    raise ValueError("the summary CRC-32 does not match: the file is corrupt")
    except (OSError, struct.error) as exc:
        raise ValueError(f"Cannot read ROS bag {where}: {exc}.") from None
    except ValueError as exc:
        raise ValueError(f"Cannot read ROS bag {where}: {exc}.") from None


def _normalise_msgtype(msgtype):
    parts = str(msgtype).split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return str(msgtype)


def _type_definitions(get_types_from_msg, msgdefs):
    types = {}
    for name, text in {**GAZEBO_MSG_DEFINITIONS, **(msgdefs or {})}.items():
        types.update(get_types_from_msg(text, _normalise_msgtype(name)))
    return types


def _bag_error(where, problem, exc):
    detail = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    return ValueError(
        f"Cannot read ROS bag {where}: {problem} ({detail}). The bag may be truncated, "
        "corrupt, still being recorded, or not a ROS bag."
    )


def _vectors(items, what, where):
    if len(items) == 0:
        return np.empty((0, 3))
    try:
        return np.array([[v.x, v.y, v.z] for v in items], dtype=np.float64)
    except AttributeError:
        raise ValueError(f"{where}: {what} are not 3-vectors.") from None


def _contacts_state(msg, forces, torques, collision, where):
    """Contacts of one ContactsState message as an (n, 6 | 9 | 12) array."""
    blocks = []
    for s, state in enumerate(msg.states):
        if collision is not None and not (
            collision in state.collision1_name or collision in state.collision2_name
        ):
            continue
        here = f"{where}, state {s}"
        pos = _vectors(state.contact_positions, "contact_positions", here)
        nrm = _vectors(state.contact_normals, "contact_normals", here)
        if nrm.shape[0] != pos.shape[0]:
            raise ValueError(
                f"{here}: {pos.shape[0]} contact_positions but {nrm.shape[0]} contact_normals."
            )
        cols = [pos, nrm]
        if forces or torques:
            if len(state.wrenches) != pos.shape[0]:
                raise ValueError(
                    f"{here}: {pos.shape[0]} contact_positions but {len(state.wrenches)} "
                    "wrenches; forces/torques need one wrench per contact."
                )
            if forces:
                cols.append(_vectors([w.force for w in state.wrenches], "forces", here))
            if torques:
                cols.append(_vectors([w.torque for w in state.wrenches], "torques", here))
        blocks.append(np.hstack(cols))
    width = 6 + 3 * bool(forces) + 3 * bool(torques)
    return np.concatenate(blocks) if blocks else np.empty((0, width))


def _header(msg):
    header = getattr(msg, "header", None)
    if header is None:
        return None, ""
    stamp = header.stamp
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec), str(getattr(header, "frame_id", ""))


def read_rosbag_contacts(
    path,
    topic,
    *,
    msgtype=CONTACTS_STATE,
    window=None,
    forces=False,
    torques=False,
    clock="header",
    start=None,
    stop=None,
    collision=None,
    extract=None,
    msgdefs=None,
):
    """Read contact messages from a ROS 1 or ROS 2 bag into :class:`~skcontact.ContactSets`.

    Parameters
    ----------
    path : str, path-like or sequence of them
        A ROS 1 ``.bag`` file (or a list of split ``.bag`` files), a ROS 2 bag folder, or a
        ROS 2 ``.db3`` / ``.mcap`` storage file.
    topic : str
        The topic to read, e.g. ``"/gripper/bumper"``.
    msgtype : str, default="gazebo_msgs/msg/ContactsState"
        Expected message type of ``topic`` (``pkg/Type`` or ``pkg/msg/Type``). Other types
        need ``extract``.
    window : float, default=None
        ``None``: one sample per message. A duration in seconds: one sample per time window
        ``[t0 + k window, t0 + (k + 1) window)`` (``t0`` the first message time), the union
        of the contacts of its messages. Windows without messages give no sample; a window
        whose messages hold no contacts gives an empty set.
    forces : bool, default=False
        Append the force of each contact (``wrenches[i].force``): 3 more columns.
    torques : bool, default=False
        Append the torque of each contact (``wrenches[i].torque``): 3 more columns, after
        the forces when both are requested (12 columns).
    clock : {"header", "bag"}, default="header"
        Message time used for ``stamp``, windows, ``start`` and ``stop``: the message's
        ``header.stamp`` (e.g. Gazebo's simulation time) or the time the bag recorded it.
    start, stop : float, default=None
        Keep only messages with ``start <= time < stop`` (seconds on ``clock``).
    collision : str, default=None
        Keep only ``ContactState`` entries whose ``collision1_name`` or ``collision2_name``
        contains this string (e.g. the collision of the object of interest).
    extract : callable, default=None
        ``extract(msg) -> array of shape (n_contacts, d)`` for other message types (return
        ``np.empty((0, d))`` for a message without contacts); then ``forces``, ``torques``
        and ``collision`` are ignored.
    msgdefs : mapping of str to str, default=None
        Extra message definitions (``{"pkg/msg/Type": "<.msg text>"}``) for bags that do not
        embed the definitions of their types.

    Returns
    -------
    ContactSets
        One set per message (or window), columns ``x, y, z, nx, ny, nz`` then ``fx, fy, fz``
        and ``tx, ty, tz`` as requested. Metadata: ``"stamp"`` (seconds; the message time,
        or the window start), ``"n_messages"`` (messages in the sample) and ``"frame_id"``
        (the header's frame, fixed-width unicode). A topic without messages gives zero
        samples.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If the bag cannot be read (truncated, corrupt, not a bag: the message names the file
        and the problem), the topic is absent or has another type, a message is inconsistent
        (e.g. fewer normals than positions), or a window mixes coordinate frames.

    Examples
    --------
    >>> from skcontact.io import read_rosbag_contacts
    >>> X = read_rosbag_contacts("grasp.bag", "/finger/bumper", window=0.1,
    ...                          forces=True)  # doctest: +SKIP
    >>> X.metadata["stamp"][:3]  # doctest: +SKIP
    array([12.3, 12.4, 12.5])
    """
    AnyReader, Stores, get_types_from_msg, get_typestore = _import_rosbags()
    paths = (
        [Path(p) for p in path]
        if isinstance(path, Sequence) and not isinstance(path, str | bytes)
        else [Path(os.fsdecode(path))]
    )
    if not paths:
        raise ValueError("path must name at least one bag.")
    where = ", ".join(repr(str(p)) for p in paths)
    for p in paths:
        if not p.exists():
            raise FileNotFoundError(f"ROS bag {str(p)!r} does not exist.")
    if clock not in ("header", "bag"):
        raise ValueError(f"clock must be 'header' or 'bag', got {clock!r}.")
    if window is not None:
        if not (np.isfinite(window) and window > 0):
            raise ValueError(f"window must be a positive number of seconds, got {window!r}.")
        window = max(1, round(float(window) * 1e9))  # nanoseconds, exact window arithmetic
    start_ns = None if start is None else round(float(start) * 1e9)
    stop_ns = None if stop is None else round(float(stop) * 1e9)
    msgtype = _normalise_msgtype(msgtype)
    if extract is None and msgtype != CONTACTS_STATE:
        raise ValueError(
            f"msgtype {msgtype!r} is not {CONTACTS_STATE!r}; pass extract=callable(msg) "
            "returning the (n_contacts, d) array of each message."
        )
    for p in paths:
        for file in sorted(p.glob("*.mcap")) if p.is_dir() else [p]:
            if file.suffix == ".mcap":
                _verify_mcap_checksums(file, where)
    is_ros1 = all(p.suffix == ".bag" for p in paths)
    try:
        types = _type_definitions(get_types_from_msg, msgdefs)
    except Exception as exc:
        raise ValueError(f"msgdefs could not be parsed ({exc}).") from None
    default_store = get_typestore(Stores.ROS1_NOETIC if is_ros1 else Stores.LATEST)
    default_store.register(types)

    try:
        reader = AnyReader(paths, default_typestore=default_store)
        reader.open()
    except FileNotFoundError as exc:
        raise FileNotFoundError(f"ROS bag {where}: {exc}") from None
    except Exception as exc:
        raise _bag_error(where, "the file cannot be opened", exc) from None

    records = []  # (time, frame_id, contacts)
    try:
        connections = [c for c in reader.connections if c.topic == topic]
        if not connections:
            topics = sorted({c.topic for c in reader.connections})
            raise ValueError(f"ROS bag {where} has no topic {topic!r}; topics: {topics}.")
        found = {_normalise_msgtype(c.msgtype) for c in connections}
        if found != {msgtype}:
            raise ValueError(
                f"ROS bag {where}: topic {topic!r} carries {sorted(found)}, not {msgtype!r}."
            )
        missing = {c.msgtype for c in connections} - set(reader.typestore.fielddefs)
        if missing:
            try:
                reader.typestore.register(types)
            except Exception as exc:
                raise _bag_error(where, "its message definitions conflict", exc) from None
        iterator = reader.messages(connections=connections)
        k = 0
        while True:
            try:
                item = next(iterator)
            except StopIteration:
                break
            except Exception as exc:
                raise _bag_error(where, f"reading message {k} of {topic!r} failed", exc) from None
            conn, bag_time, raw = item
            try:
                msg = reader.deserialize(raw, conn.msgtype)
            except Exception as exc:
                raise _bag_error(
                    where, f"message {k} of {topic!r} cannot be decoded", exc
                ) from None
            here = f"ROS bag {where}, topic {topic!r}, message {k}"
            header_time, frame_id = _header(msg)
            if clock == "bag" or header_time is None:
                if clock == "header":
                    raise ValueError(f"{here}: the message has no header; use clock='bag'.")
                t = int(bag_time)
            else:
                t = header_time
            k += 1
            if (start_ns is not None and t < start_ns) or (stop_ns is not None and t >= stop_ns):
                continue
            if extract is None:
                contacts = _contacts_state(msg, forces, torques, collision, here)
            else:
                contacts = np.asarray(extract(msg), dtype=np.float64)
                if contacts.ndim != 2:
                    raise ValueError(
                        f"{here}: extract returned shape {contacts.shape}, not (n_contacts, d)."
                    )
            records.append((t, frame_id, contacts))
    finally:
        reader.close()
    return _assemble(records, window, forces, torques, extract, where)


def _assemble(records, window, forces, torques, extract, where):
    widths = {r[2].shape[1] for r in records}
    if len(widths) > 1:
        raise ValueError(f"ROS bag {where}: messages give contacts of widths {sorted(widths)}.")
    if widths:
        width = widths.pop()
    else:
        width = 6 + 3 * bool(forces) + 3 * bool(torques) if extract is None else 0
    if not records:
        return ContactSets(
            np.empty((0, width)),
            np.zeros(1, dtype=np.int64),
            metadata={
                "stamp": np.empty(0),
                "n_messages": np.empty(0, dtype=np.int64),
                "frame_id": np.empty(0, dtype="<U1"),
            },
        )
    times = np.array([r[0] for r in records], dtype=np.int64)  # nanoseconds
    frames = [r[1] for r in records]
    if window is None:
        groups = [[i] for i in range(len(records))]
        stamps_ns = times
    else:
        t0 = times.min()
        bins = (times - t0) // window
        keys, inverse = np.unique(bins, return_inverse=True)
        groups = [np.flatnonzero(inverse == j).tolist() for j in range(keys.size)]
        stamps_ns = t0 + keys * window
    stamps = stamps_ns / 1e9
    sets, counts, frame_ids = [], [], []
    for g, members in enumerate(groups):
        names = {frames[i] for i in members}
        if len(names) > 1:
            raise ValueError(
                f"ROS bag {where}: window {g} (t = {stamps[g]:.9g} s) mixes coordinate frames "
                f"{sorted(names)}; use a shorter window or read the frames separately."
            )
        sets.append(np.concatenate([records[i][2] for i in members]).reshape(-1, width))
        counts.append(len(members))
        frame_ids.append(frames[members[0]])
    sizes = np.array([s.shape[0] for s in sets], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    metadata = {
        "stamp": np.asarray(stamps, dtype=np.float64),
        "n_messages": np.array(counts, dtype=np.int64),
        "frame_id": np.array(frame_ids, dtype=str),
    }
    try:
        return ContactSets(np.concatenate(sets), offsets, metadata=metadata)
    except ValueError as exc:
        raise ValueError(f"ROS bag {where}: {exc}") from None
