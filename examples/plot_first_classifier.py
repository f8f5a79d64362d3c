"""
====================================
A first classifier: stable stacking
====================================

Predict whether a block placed on other blocks stays put, from the contacts between them.
:func:`~skcontact.datasets.make_stacking` generates scenes labelled by rigid-body statics;
the contacts are expressed in a gravity-aligned interaction frame, compared with the
Bhattacharyya kernel and classified by kernel logistic regression.
"""

import matplotlib.pyplot as plt
from sklearn.model_selection import StratifiedKFold, cross_val_predict
from sklearn.pipeline import make_pipeline

from skcontact.datasets import make_stacking
from skcontact.frames import ContactFrameAligner
from skcontact.kernels import BhattacharyyaKernel
from skcontact.linear_model import KernelLogisticRegression

data = make_stacking(n_samples=60, random_state=0)
X, y = data.contacts, data.target  # 60 contact sets (metres, unit normals), 1 = stable

model = make_pipeline(
    ContactFrameAligner(),  # origin at the top block, first axis along gravity
    BhattacharyyaKernel(sigma_p=0.01, sigma_n=0.25),  # 1 cm, ~15 degrees
    KernelLogisticRegression(C=10.0),
)
cv = StratifiedKFold(5, shuffle=True, random_state=0)
proba = cross_val_predict(model, X, y, cv=cv, method="predict_proba")[:, 1]
print(f"cross-validated accuracy: {((proba > 0.5) == y).mean():.2f}")

# %%
# The predicted probability of standing, against the physical stability margin (how far the
# centre of mass lies inside the support polygon; negative: outside, the block falls).
fig, ax = plt.subplots(figsize=(6, 4))
ax.scatter(1000 * data.stability_margin.clip(-0.03, None), proba, c=y, cmap="coolwarm")
ax.axvline(0.0, color="k", lw=0.8)
ax.set(xlabel="stability margin (mm)", ylabel="P(stable)", title="Stacking, 5-fold CV")
plt.show()
