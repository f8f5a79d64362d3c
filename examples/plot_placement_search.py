"""
=============================================
Placing a block: top-down placement search
=============================================

Where should the robot put an arch-shaped block on a scene with two blocks and a gap between
them? :class:`~skcontact.placement.PlacementSearch` tries positions along a strip; at each it
lowers the block's point-cloud model top-down in 5 mm steps until it touches the observed
scene cloud, extracts the contacts the block would make there, and asks a classifier trained
on stable and unstable placements (kernel logistic regression with the Bhattacharyya kernel,
``Sigma0 = 0``, on 60 :func:`~skcontact.datasets.make_stacking` scenes) how likely the block
is to stay put (Kroemer et al. 2018, Section 3.3.3).
"""

import matplotlib.pyplot as plt
import numpy as np
from sklearn.pipeline import make_pipeline

from skcontact.datasets import make_stacking
from skcontact.experiments.towers import build_towers, toy_blocks
from skcontact.frames import ContactFrameAligner
from skcontact.kernels import BhattacharyyaKernel
from skcontact.linear_model import KernelLogisticRegression
from skcontact.placement import PlacementSearch, top_surface_cloud
from skcontact.plotting import plot_towers

data = make_stacking(n_samples=60, random_state=0)
X = ContactFrameAligner(frame="axis", origin="metadata", axis="metadata").fit_transform(
    data.contacts
)
classifier = make_pipeline(
    BhattacharyyaKernel(sigma_p=0.0, sigma_n=0.0), KernelLogisticRegression(C=10.0)
).fit(X, data.target)

# %%
# The scene: two 3.5 cm cubes with a 1 cm gap, seen from above by a depth camera (top faces
# only, 1 mm noise). The block: a 9 cm arch, as a full point-cloud model (5 mm grid, 0.5 mm
# noise on the points, slightly noisy normals).
rng = np.random.RandomState(0)
blocks = toy_blocks()
bases = [blocks["cube"].transformed(0.0, (s * 0.0225, 0.0, 0.0)) for s in (-1, 1)]
scene = top_surface_cloud(bases, noise=0.001, random_state=rng)
model = blocks["arch"].sample_surface(0.005)
model[:, :3] += rng.normal(scale=0.0005, size=(len(model), 3))
model[:, 3:] += rng.normal(scale=0.05, size=(len(model), 3))
model[:, 3:] /= np.linalg.norm(model[:, 3:], axis=1, keepdims=True)

search = PlacementSearch(classifier)  # 20 positions, 7.5 mm apart; 5 mm vertical steps
result = search.search(model, scene)
best = result.best_index
print(
    f"best offset {1000 * result.offsets[best]:.1f} mm, P(stable) = {result.best_probability:.2f}"
)

# %%
# Left: the probability of a stable placement along the strip (grey: nothing under the
# block). Right: side view of the scene cloud and the block at the best pose; its contacts
# with the scene in red. The arch goes across the gap, one leg on each block.
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
colors = np.where(result.supported, "tab:blue", "0.7")
ax1.bar(1000 * result.offsets, result.probabilities, width=6, color=colors)
ax1.axvline(1000 * result.offsets[best], color="tab:red", ls="--", lw=1)
ax1.set(xlabel="position along the strip (mm)", ylabel="P(stable)", ylim=(0, 1))
placed = result.placed_cloud()
contacts = result.contacts[best]
ax2.scatter(100 * scene[:, 0], 100 * scene[:, 2], s=4, c="0.4", label="scene (top view)")
ax2.scatter(100 * placed[:, 0], 100 * placed[:, 2], s=4, c="tab:blue", label="block model")
ax2.scatter(100 * contacts[:, 0], 100 * contacts[:, 2], s=8, c="tab:red", label="contacts")
ax2.set(xlabel="x (cm)", ylabel="z (cm)", aspect="equal")
ax2.set_ylim(2.5, 8.5)
ax2.legend(fontsize=8, loc="center")
fig.tight_layout()

# %%
# The same search builds towers: five predefined sequences of five toy blocks on a small
# board, each tower checked for static equilibrium after every placement.
towers = build_towers(search, random_state=0)
print(f"{towers.n_placed} of {towers.n_attempted} blocks placed without collapse")
plot_towers(towers)
plt.show()
