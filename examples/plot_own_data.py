"""
===============================
Classify your own contacts
===============================

Bring contacts from your own pipeline into skcontact: a long pandas table (one row per
contact, e.g. exported from a logging system), a MuJoCo simulation, or a ROS bag recorded
from Gazebo's bumper sensor. Each becomes a :class:`~skcontact.ContactSets` (one set of
contacts per trial, with per-trial metadata), which can be saved to a pickle-free ``.npz``
file and fed to a scikit-learn pipeline.
"""

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from skcontact.io import (
    from_dataframe,
    load_contact_sets,
    read_rosbag_contacts,
    record_contacts,
    save_contact_sets,
    to_dataframe,
)

# %%
# From a long table
# -----------------
# One row per contact: a trial id, the contact position and normal, and per-trial columns
# (here the outcome). Trial ids may be strings; the original ids are kept as metadata.
table = pd.DataFrame(
    {
        "trial": ["grasp-a", "grasp-a", "grasp-a", "grasp-b", "grasp-b"],
        "px": [0.02, -0.02, 0.00, 0.03, 0.03],
        "py": [0.00, 0.00, 0.02, -0.01, 0.01],
        "pz": [0.10, 0.10, 0.11, 0.09, 0.09],
        "nx": [-1.0, 1.0, 0.0, -1.0, -1.0],
        "ny": [0.0, 0.0, -1.0, 0.0, 0.0],
        "nz": [0.0, 0.0, 0.0, 0.0, 0.0],
        "lifted": [True, True, True, False, False],
    }
)
X_table = from_dataframe(
    table,
    sample_column="trial",
    feature_columns=["px", "py", "pz", "nx", "ny", "nz"],
    metadata_columns=["lifted"],
)
print(X_table, X_table.metadata["trial"], X_table.metadata["lifted"])

# %%
# :func:`~skcontact.io.to_dataframe` goes the other way (metadata in ``meta:`` columns);
# :func:`~skcontact.io.read_contacts_csv` / :func:`~skcontact.io.write_contacts_csv` and the
# Parquet pair do the same through files.
print(to_dataframe(X_table).head())

# %%
# From a MuJoCo simulation
# ------------------------
# A box is placed on a fixed support at random offsets; it stays if its centre of mass lies
# above the support, and tips over otherwise. :func:`~skcontact.io.record_contacts` reads the
# contacts of each initial placement (normals out of the placed box, world frame) together
# with the box pose as ``origin`` / ``rotation`` metadata; a short simulation of each
# placement gives the label.
import mujoco

xml = """
<mujoco>
  <option timestep="0.004"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="support" pos="0 0 0.05"><geom type="box" size="0.08 0.08 0.05"/></body>
    <body name="block" pos="0 0 0.3"><freejoint/><geom type="box" size="0.05 0.05 0.03"/></body>
  </worldbody>
</mujoco>"""
model = mujoco.MjModel.from_xml_string(xml)
data = mujoco.MjData(model)
rng = np.random.default_rng(0)
n_trials = 60
states = np.zeros((n_trials, model.nq))
offsets = rng.uniform(-0.13, 0.13, size=(n_trials, 2))
states[:, :2] = offsets
states[:, 2] = 0.1 + 0.03 - 1e-4  # resting on the support's top face
yaw = rng.uniform(-0.4, 0.4, size=n_trials)
states[:, 3] = np.cos(yaw / 2)
states[:, 6] = np.sin(yaw / 2)
X_sim = record_contacts(model, data, "block", "support", states=states)

y = np.empty(n_trials, dtype=int)
for i, q in enumerate(states):  # label by simulating 0.8 s
    mujoco.mj_resetData(model, data)
    data.qpos[:] = q
    for _ in range(200):
        mujoco.mj_step(model, data)
    y[i] = data.qpos[2] > 0.12  # still on the support
print(X_sim, "stays:", y.sum(), "of", n_trials)

# %%
# The contacts of a few placements, seen from above (dots: contacts, cross: the block's
# centre of mass).
fig, axes = plt.subplots(1, 4, figsize=(10, 2.8), sharex=True, sharey=True)
for ax, i in zip(axes, [*np.flatnonzero(y == 1)[:2], *np.flatnonzero(y == 0)[:2]]):
    ax.add_patch(plt.Rectangle((-0.08, -0.08), 0.16, 0.16, color="0.85"))
    ax.scatter(X_sim[i][:, 0], X_sim[i][:, 1], s=15)
    ax.plot(*X_sim.metadata["origin"][i, :2], "kx")
    ax.set(title="stays" if y[i] else "falls", aspect="equal", xlim=(-0.2, 0.2), ylim=(-0.2, 0.2))
plt.tight_layout()

# %%
# Saving and loading
# ------------------
# A documented ``.npz`` layout (points, offsets, ``meta__<name>`` arrays, a format
# version) that loads with ``allow_pickle=False``.
import tempfile
from pathlib import Path

workdir = Path(tempfile.mkdtemp())
path = save_contact_sets(workdir / "placements.npz", X_sim)
X_sim = load_contact_sets(path)
print(sorted(X_sim.metadata))

# %%
# From a ROS bag
# --------------
# :func:`~skcontact.io.read_rosbag_contacts` reads Gazebo ``ContactsState`` messages from
# ROS 1 (``.bag``) and ROS 2 (folder, ``.db3`` or ``.mcap``) bags with the pure-Python
# ``rosbags`` package (``pip install skcontact[ros]``)::
#
#     X = read_rosbag_contacts("run.bag", "/block/bumper", window=0.05, forces=True)
#
# one sample per message, or per time window of ``window`` seconds, with the time stamps as
# ``"stamp"`` metadata. Here a bag is written from a simulated fall so that the call runs.
try:
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    from skcontact.io import GAZEBO_MSG_DEFINITIONS
except ImportError:
    print("rosbags is not installed: pip install skcontact[ros]")
else:
    store = get_typestore(Stores.ROS2_HUMBLE)
    for name, text in GAZEBO_MSG_DEFINITIONS.items():
        store.register(get_types_from_msg(text, name))
    T = store.types
    Vec, Wrench = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Wrench"]
    mujoco.mj_resetData(model, data)
    data.qpos[:] = states[np.flatnonzero(y == 0)[0]]
    fall = record_contacts(model, data, "block", n_steps=200, every=5, forces=True)
    bag = workdir / "fall_bag"
    with Writer(bag, version=9) as writer:
        conn = writer.add_connection(
            "/block/bumper", "gazebo_msgs/msg/ContactsState", typestore=store
        )
        for contacts, t in zip(fall, fall.metadata["time"]):
            vecs = [[Vec(x=a, y=b, z=c) for a, b, c in contacts[:, k : k + 3]] for k in (0, 3, 6)]
            state = T["gazebo_msgs/msg/ContactState"](
                info="",
                collision1_name="block::geom",
                collision2_name="world::geom",
                wrenches=[Wrench(force=f, torque=Vec(x=0.0, y=0.0, z=0.0)) for f in vecs[2]],
                total_wrench=Wrench(
                    force=Vec(x=0.0, y=0.0, z=0.0), torque=Vec(x=0.0, y=0.0, z=0.0)
                ),
                contact_positions=vecs[0],
                contact_normals=vecs[1],
                depths=np.zeros(len(contacts)),
            )
            ns = round(t * 1e9)
            stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
            header = T["std_msgs/msg/Header"](stamp=stamp, frame_id="world")
            msg = T["gazebo_msgs/msg/ContactsState"](header=header, states=[state])
            writer.write(conn, ns, store.serialize_cdr(msg, msg.__msgtype__))

    X_bag = read_rosbag_contacts(bag, "/block/bumper", window=0.1, forces=True)
    print(X_bag)
    print("contacts per 0.1 s window:", X_bag.counts.tolist())

# %%
# Classify
# --------
# Contacts are expressed in a frame at the block's centre with its first axis along gravity,
# compared with the Bhattacharyya kernel and classified by an SVM on the precomputed Gram
# matrix.
from sklearn.model_selection import StratifiedKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.svm import SVC

from skcontact.frames import ContactFrameAligner
from skcontact.kernels import BhattacharyyaKernel

clf = make_pipeline(
    ContactFrameAligner(),
    BhattacharyyaKernel(sigma_p=0.02, sigma_n=0.3),
    SVC(kernel="precomputed", C=10.0),
)
scores = cross_val_score(clf, X_sim, y, cv=StratifiedKFold(5, shuffle=True, random_state=0))
print(f"5-fold accuracy: {scores.mean():.2f} (majority class: {max(y.mean(), 1 - y.mean()):.2f})")
plt.show()
