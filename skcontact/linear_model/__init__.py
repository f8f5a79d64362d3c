"""Kernel logistic regression (Kroemer et al., Section 2.4).

The classifier models the probability of the positive class as

.. math::

    p(y = 1 \\mid x) = \\sigma\\Big(\\theta_0 + \\sum_{j=1}^{m} \\theta_j k(x, x_j)\\Big),

with :math:`\\sigma(a) = 1 / (1 + e^{-a})`, and fits the weights by Newton's method (iteratively
reweighted least squares) in the dual, i.e. directly on the Gram matrix of the training samples.

The estimator is in ``_logistic.py``, the Newton/IRLS solver in ``_newton.py`` and the
process-wide BLAS-thread control of its small systems in ``_blas.py``.
"""

from ._logistic import KernelLogisticRegression

__all__ = ["KernelLogisticRegression"]
