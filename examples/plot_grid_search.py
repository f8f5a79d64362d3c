"""
===============================================
Tuning sigma_p, sigma_n and C with GridSearchCV
===============================================

The Bhattacharyya kernel's hyperparameter covariance ``Sigma0`` says which contacts count as
similar: ``sigma_p`` (metres) for the positions and ``sigma_n`` for the unit normals. The paper
selects them, together with the classifier's regularisation, by grid search with an inner
cross-validation. Here :class:`~sklearn.model_selection.GridSearchCV` searches the paper's
stacking grid on :func:`~skcontact.datasets.make_stacking` scenes.

Every fold of the search receives a *view* of the same :class:`~skcontact.ContactSets`, so the
kernel computes the Gram matrix of the whole dataset once per ``(sigma_p, sigma_n)`` and
slices it for all folds and all values of ``C``.
"""

import time

import matplotlib.pyplot as plt
import numpy as np
from sklearn.model_selection import GridSearchCV, StratifiedKFold
from sklearn.pipeline import make_pipeline

from skcontact.datasets import make_stacking
from skcontact.frames import ContactFrameAligner
from skcontact.kernels import BhattacharyyaKernel, iso_grid
from skcontact.linear_model import KernelLogisticRegression

data = make_stacking(n_samples=60, random_state=0)
X = ContactFrameAligner().fit_transform(data.contacts)  # gravity-aligned interaction frame
y = data.target

# %%
# The grid: the paper's stacking grid for ``sigma_p`` (0 to 10 cm) and ``sigma_n`` (0 to 1),
# addressed through the pipeline's step names, and three values of ``C``.
model = make_pipeline(BhattacharyyaKernel(), KernelLogisticRegression())
param_grid = iso_grid(variant="stacking", prefix="bhattacharyyakernel__")
param_grid["kernellogisticregression__C"] = [1.0, 10.0, 100.0]
print({name: values for name, values in param_grid.items()})

cv = StratifiedKFold(5, shuffle=True, random_state=0)
search = GridSearchCV(model, param_grid, cv=cv)
start = time.perf_counter()
search.fit(X, y)
n_fits = len(search.cv_results_["params"]) * cv.get_n_splits()
print(f"{n_fits} fits in {time.perf_counter() - start:.1f} s")
print("best:", search.best_params_, f"accuracy {search.best_score_:.2f}")

# %%
# Mean cross-validated accuracy over ``(sigma_p, sigma_n)``, at the best ``C``. Position
# length scales of several centimetres -- the size of the blocks themselves -- blur where the
# top block is supported, and the accuracy drops. (With only 60 scenes, neighbouring cells
# differ by one or two scenes; the paper's learning-curve protocol averages over resampled
# training sets for that reason, see :func:`~skcontact.model_selection.contact_learning_curve`.)
sp = param_grid["bhattacharyyakernel__sigma_p"]
sn = param_grid["bhattacharyyakernel__sigma_n"]
best_c = search.best_params_["kernellogisticregression__C"]
results = search.cv_results_
scores = np.full((len(sp), len(sn)), np.nan)
for params, score in zip(results["params"], results["mean_test_score"]):
    if params["kernellogisticregression__C"] == best_c:
        i = sp.index(params["bhattacharyyakernel__sigma_p"])
        j = sn.index(params["bhattacharyyakernel__sigma_n"])
        scores[i, j] = score

fig, ax = plt.subplots(figsize=(6, 4.5))
im = ax.imshow(scores, origin="lower", cmap="viridis")
ax.set_xticks(range(len(sn)), [f"{v:g}" for v in sn])
ax.set_yticks(range(len(sp)), [f"{100 * v:g}" for v in sp])
ax.set(xlabel="sigma_n", ylabel="sigma_p (cm)", title=f"CV accuracy (C = {best_c:g})")
for i in range(len(sp)):
    for j in range(len(sn)):
        ax.text(j, i, f"{scores[i, j]:.2f}", ha="center", va="center", color="w", fontsize=8)
fig.colorbar(im, ax=ax)
plt.show()
