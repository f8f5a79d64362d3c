"""Learned kernel hyperparameters: the Bhattacharyya kernel as a Gaussian-process kernel.

Grid search over the hyperparameter covariance ``Sigma0`` grows exponentially with the
number of per-dimension (ARD) standard deviations (Kroemer et al., 2018, Section 3.3.2). This
module makes the hyperparameters differentiable instead:

* :class:`BhattacharyyaGPKernel` -- the Bhattacharyya kernel as a
  :class:`sklearn.gaussian_process.kernels.Kernel` on contact sets, with hyperparameters
  ``log sigma_p``, ``log sigma_n`` (ISO) or ``log sigma0`` per dimension (ARD) and analytic
  gradients, so that :class:`~sklearn.gaussian_process.GaussianProcessClassifier` can fit
  them by maximising its (Laplace) log-marginal likelihood;
* :class:`ContactCountGPKernel` -- the contact-count kernel likewise (learn
  ``BhattacharyyaGPKernel() * ContactCountGPKernel()`` together);
* :func:`as_gp_input` -- contact sets in the form ``GaussianProcessClassifier`` accepts;
* :func:`tune_kernel_hyperparameters` -- maximises the Laplace log-marginal likelihood of
  ``C * kernel`` with L-BFGS-B (summed over the one-vs-rest problems of a multiclass task);
* :class:`LearnedKernelLogisticRegression` -- kernel logistic regression whose kernel
  hyperparameters and ``C`` are set that way instead of by a grid search;
* :func:`as_kernel_transformer`, :class:`GPKernelTransformer` -- (learned)
  Gaussian-process kernels as kernel transformers (``fit`` / ``transform`` returning Gram
  rows).

Gradient of the Bhattacharyya kernel
------------------------------------
With ``Sigma_i = C_i + Sigma0 + reg I``, ``Sigma0 = diag(s)``, ``s_k = sigma_k**2``,
``S = (Sigma_i + Sigma_j) / 2``, ``dmu = mu_i - mu_j`` and ``k = exp(-D_B)``,

``D_B = 1/8 dmu^T S^-1 dmu + 1/2 ln det S - 1/4 ln det Sigma_i - 1/4 ln det Sigma_j``.

Since ``d Sigma_i / d s_k = d S / d s_k = E_kk``,

``d D_B / d s_k = -1/8 (S^-1 dmu)_k**2 + 1/2 (S^-1)_kk - 1/4 (Sigma_i^-1)_kk
- 1/4 (Sigma_j^-1)_kk``,

``d k / d log sigma_k = -k * 2 s_k * d D_B / d s_k``; a shared ``sigma`` (ISO ``sigma_p``)
sums the terms of its dimensions. Pairs with an empty set have constant values (0 or 1) and
zero gradient.
"""

from ._input import as_gp_input
from ._kernels import BhattacharyyaGPKernel, ContactCountGPKernel
from ._learned import LearnedKernelLogisticRegression
from ._transformer import GPKernelTransformer, as_kernel_transformer
from ._tuning import tune_kernel_hyperparameters

__all__ = [
    "BhattacharyyaGPKernel",
    "ContactCountGPKernel",
    "GPKernelTransformer",
    "LearnedKernelLogisticRegression",
    "as_gp_input",
    "as_kernel_transformer",
    "tune_kernel_hyperparameters",
]
