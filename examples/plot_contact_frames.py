"""
=====================================
Interaction frames: aligning contacts
=====================================

Contacts are recorded in the world frame, where two placements of the same kind look
different simply because they happen at different places and yaw angles. The paper
(Section 2.2) expresses each sample's contacts in an *interaction frame*: here the origin is
the top block's centre and the first axis ``a_x`` is gravity; the second axis ``a_y`` is the
horizontal direction in which the contacts spread most, signed towards the contacts' mean,
and ``a_z = a_x x a_y`` completes a right-handed frame.
:class:`~skcontact.frames.ContactFrameAligner` computes these frames and maps the contacts.
"""

import matplotlib.pyplot as plt
import numpy as np

from skcontact.datasets import make_stacking
from skcontact.frames import ContactFrameAligner
from skcontact.plotting import plot_contacts

data = make_stacking(n_samples=40, random_state=3)
rows = [0, 7, 28, 1]  # four box-on-box scenes at different positions and yaw angles
X_world = data.contacts[rows]
X_frame = ContactFrameAligner(frame="axis").fit_transform(X_world)
R = X_frame.metadata["frame_rotation"]  # (4, 3, 3), columns = a_x, a_y, a_z in world coords
rho = X_frame.metadata["frame_origin"]  # (4, 3)

# %%
# Top row: the contacts seen from above in the world frame, with the frame's origin and its
# horizontal axes. Bottom row: the same contacts in their interaction frames, also seen from
# above: the patches of all four scenes are now aligned along ``a_y``, with their mean on the
# positive side.
fig, axes = plt.subplots(2, 4, figsize=(12, 6.2))
for k in range(len(rows)):
    world, frame = X_world[k], X_frame[k]
    ax = axes[0, k]
    ax.scatter(world[:, 0], world[:, 1], s=6, color="0.35")
    for axis, color, name in ((1, "C3", "a_y"), (2, "C0", "a_z")):
        direction = 0.02 * R[k, :2, axis]
        ax.annotate(
            "",
            xy=rho[k, :2] + direction,
            xytext=rho[k, :2],
            arrowprops={"arrowstyle": "->", "color": color, "lw": 2},
        )
        ax.text(*(rho[k, :2] + 1.15 * direction), name, color=color, fontsize=9)
    ax.plot(*rho[k, :2], "k+", ms=10)
    ax.set_title(f"scene {rows[k]}: world frame", fontsize=10)
    ax.set_xlabel("x (m)")
    ax = axes[1, k]
    ax.scatter(frame[:, 1], frame[:, 2], s=6, color="C2")
    ax.plot(0, 0, "k+", ms=10)
    ax.set_title("interaction frame", fontsize=10)
    ax.set_xlabel("a_y (m)")
axes[0, 0].set_ylabel("y (m)")
axes[1, 0].set_ylabel("a_z (m)")
half = 0.045  # every panel shows 9 cm x 9 cm around the frame origin
for k, ax in enumerate(axes[0]):
    ax.set(xlim=(rho[k, 0] - half, rho[k, 0] + half), ylim=(rho[k, 1] - half, rho[k, 1] + half))
for ax in axes[1]:
    # a_x points down, so seen from above a_z points down the page.
    ax.set(xlim=(-half, half), ylim=(half, -half))
for ax in axes.ravel():
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
fig.tight_layout()
plt.show()

# %%
# The first axis is gravity, ``(0, 0, -1)``, for every scene; the second differs from scene to
# scene because the contact patches are oriented differently.
print("a_x per scene:\n", np.round(R[:, :, 0], 3) + 0.0)
print("a_y per scene:\n", np.round(R[:, :, 1], 3) + 0.0)

# %%
# In 3-D, with the surface normals: the contacts of scene 0 in its interaction frame. They lie
# below the origin (positive ``a_x``, along gravity) with normals pointing down, towards the
# base block.
ax = plot_contacts(X_frame[[0]], title="Scene 0 in its interaction frame", s=10)
ax.set(xlabel="a_x (m)", ylabel="a_y (m)", zlabel="a_z (m)")
plt.show()
