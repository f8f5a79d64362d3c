"""
===================================
Discovering interaction types
===================================

Without labels, the Bhattacharyya kernel can still group interactions into types. Following
the paper's clustering experiment (Section 3.4), scenes of placing, inserting, cutting,
wiping and pushing from :func:`~skcontact.datasets.make_interactions` are expressed in a
gravity-aligned interaction frame and clustered by
:class:`~skcontact.cluster.SpectralContactClustering`, which also chooses the number of
clusters (``n_clusters="auto"``: the best-scoring of many clusterings with random ``kappa``).
The true types are used only to evaluate the result.
"""

import matplotlib.pyplot as plt
import numpy as np
from sklearn.metrics import adjusted_rand_score

from skcontact.cluster import SpectralContactClustering
from skcontact.datasets import make_interactions
from skcontact.frames import ContactFrameAligner
from skcontact.kernels import BhattacharyyaKernel
from skcontact.plotting import plot_coclustering, plot_kernel_matrix

data = make_interactions(n_per_type=5, random_state=0)
X = ContactFrameAligner().fit_transform(data.contacts)
names = list(data.target_names)
type_names = np.asarray(names)[data.target]  # the true type of every scene
order = np.argsort(type_names, kind="stable")  # the order plot_kernel_matrix uses

# %%
# The paper's two settings: ``sigma_p = 3.5 cm`` with ``sigma_n = 0.35`` and with the ten
# times smaller ``sigma_n = 0.035``, which makes the kernel sensitive to the spread of the
# normals around a knife's edge. 300 clusterings per setting keep the example fast (the paper
# uses 1500, the default).
settings = [(0.035, 0.35), (0.035, 0.035)]
fig, axes = plt.subplots(2, 2, figsize=(10, 9))
for row, (sigma_p, sigma_n) in enumerate(settings):
    K = BhattacharyyaKernel(sigma_p=sigma_p, sigma_n=sigma_n).fit_transform(X)
    model = SpectralContactClustering(n_trials=300, random_state=0).fit(K)
    ari = adjusted_rand_score(data.target, model.labels_)
    print(f"sigma_n = {sigma_n}: {model.n_clusters_} clusters, adjusted Rand index {ari:.2f}")
    for c in range(model.n_clusters_):
        members = sorted({names[t] for t in data.target[model.labels_ == c]})
        print(f"  cluster {c}: {' + '.join(members)}")
    plot_kernel_matrix(K, ax=axes[row, 0], labels=type_names, vmin=0.0, vmax=1.0)
    axes[row, 0].set_title(f"kernel, sigma_p = 3.5 cm, sigma_n = {sigma_n}")
    plot_coclustering(model.labels_, ax=axes[row, 1], order=order)
    axes[row, 1].set_title(f"{model.n_clusters_} clusters found (ARI {ari:.2f})")
fig.suptitle("Left: kernel values; right: pairs put in the same cluster (five scenes per type)")
fig.tight_layout()
plt.show()

# %%
# The score that picks the clustering: pairs in one cluster contribute their kernel value,
# pairs in different clusters one minus it. Its best value over the trials with each
# ``kappa`` shows why the heuristic settles where it does.
best = {}
for kappa, score in zip(model.trial_n_clusters_, model.trial_scores_):
    best[int(kappa)] = max(best.get(int(kappa), -np.inf), score)
fig, ax = plt.subplots(figsize=(5.5, 3.5))
ax.plot(list(best), list(best.values()), "o-")
ax.set(xlabel="number of clusters kappa", ylabel="best score", title="sigma_n = 0.035")
plt.show()
