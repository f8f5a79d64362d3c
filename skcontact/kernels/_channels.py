"""Samples with several named contact sets (channels) and a kernel applied per channel.

A scene often has more than one set of contacts: the hand-object and the object-table
contacts of a grasp, or the contacts of a block with each of its neighbours. The paper
(Section 2.3) combines one basic kernel per set by multiplying or adding them.
:class:`MultiChannelContactSets` holds such samples -- one :class:`~skcontact.ContactSets`
per channel name, all with the same number of samples -- and indexes all channels together,
so cross-validation hands every channel's kernel a view of its own dataset (and its Gram
cache keeps working). :class:`ChannelKernel` applies one kernel per channel and combines
the results.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from sklearn.base import TransformerMixin, _fit_context, clone
from sklearn.utils import Bunch
from sklearn.utils._param_validation import StrOptions
from sklearn.utils.metaestimators import _BaseComposition
from sklearn.utils.validation import check_is_fitted

from .._estimator import CachedParamNamesMixin
from .._multichannel import MultiChannelContactSets, check_multichannel_contact_sets
from ._compose import KernelOperatorsMixin, _check_part, combined_contact_tags

__all__ = ["ChannelKernel", "MultiChannelContactSets", "check_multichannel_contact_sets"]


class ChannelKernel(
    KernelOperatorsMixin, TransformerMixin, CachedParamNamesMixin, _BaseComposition
):
    """Apply one kernel per channel of multi-channel samples and multiply or add the results.

    For samples with channels ``c = 1..m`` (e.g. hand-object and object-table contacts),

    ``k(X_i, X_j) = prod_c k_c(X_i[c], X_j[c])`` (``combine="product"``) or
    ``sum_c k_c(X_i[c], X_j[c])`` (``combine="sum"``),

    which is positive semi-definite when every ``k_c`` is (Kroemer et al., 2018, Section 2.3).
    The kernels are given like the steps of a :class:`~sklearn.pipeline.Pipeline`, so their
    parameters are ``<channel>__<parameter>`` (``hand__sigma_p``) for ``get_params``,
    ``set_params`` and ``GridSearchCV``; a whole channel kernel can be replaced by
    ``set_params(hand=...)`` and switched off by ``set_params(table="drop")``. Weight the
    channels of a sum with :class:`~skcontact.kernels.ScaledKernel`; give one channel several
    kernels with :class:`~skcontact.kernels.ProductKernel`.

    Parameters
    ----------
    kernels : list of (str, kernel transformer or "drop") tuples
        Channel name and the kernel applied to that channel (e.g.
        :class:`~skcontact.BhattacharyyaKernel`). Names must be unique channels of the input,
        must not contain ``"__"`` and must not be ``"kernels"`` or ``"combine"``. ``"drop"``
        leaves the channel out; at least one kernel must remain.
    combine : {"product", "sum"}, default="product"
        How the channel kernels are combined.

    Attributes
    ----------
    kernels_ : list of (str, kernel transformer) tuples
        The fitted clones of the kernels that are not dropped.
    named_kernels : Bunch
        The (unfitted) kernels by channel name.

    See Also
    --------
    MultiChannelContactSets : The input container.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels import BhattacharyyaKernel
    >>> from skcontact.kernels import ChannelKernel, MultiChannelContactSets
    >>> rng = np.random.default_rng(0)
    >>> X = MultiChannelContactSets({
    ...     "hand": [rng.normal(size=(n, 6)) for n in (2, 3, 4)],
    ...     "table": [rng.normal(size=(n, 6)) for n in (3, 3, 5)],
    ... })
    >>> k = ChannelKernel([("hand", BhattacharyyaKernel(sigma_p=1.0)),
    ...                    ("table", BhattacharyyaKernel(sigma_p=1.0))])
    >>> K = k.fit_transform(X)
    >>> K_hand = BhattacharyyaKernel(sigma_p=1.0).fit_transform(X["hand"])
    >>> K_table = BhattacharyyaKernel(sigma_p=1.0).fit_transform(X["table"])
    >>> bool(np.allclose(K, K_hand * K_table))
    True
    >>> k.set_params(hand__sigma_p=0.5).named_kernels.hand.sigma_p
    0.5
    """

    _parameter_constraints: ClassVar[dict] = {
        "kernels": [list, tuple],
        "combine": [StrOptions({"product", "sum"})],
    }

    def __init__(self, kernels, combine="product"):
        self.kernels = kernels
        self.combine = combine

    def __skcontact_tags__(self):
        """Declared behaviour: combined from the channels' kernels that are not dropped.

        Returns
        -------
        tags : ContactTags
            A set kernel, exact per pair, when every kernel is (see
            :func:`~skcontact.kernels._compose.combined_contact_tags`).
        """
        kernels = self.kernels if isinstance(self.kernels, list | tuple) else []
        parts = [
            item[1]
            for item in kernels
            if isinstance(item, tuple) and len(item) == 2 and not isinstance(item[1], str)
        ]
        return combined_contact_tags(parts)

    # ------------------------------------------------------------------ parameters
    def get_params(self, deep=True):
        """Get the parameters, including ``<channel>__<parameter>`` of the kernels.

        Parameters
        ----------
        deep : bool, default=True
            Include the kernels' parameters.

        Returns
        -------
        params : dict
            Parameter names mapped to their values.
        """
        return self._get_params("kernels", deep=deep)

    def set_params(self, **params):
        """Set parameters; ``<channel>=kernel`` replaces a channel's kernel.

        Parameters
        ----------
        **params : dict
            Parameters, e.g. ``hand__sigma_p=0.02`` or ``table="drop"``.

        Returns
        -------
        self : ChannelKernel
            This kernel.
        """
        self._set_params("kernels", **params)
        return self

    @property
    def named_kernels(self):
        """The kernels by channel name (a :class:`~sklearn.utils.Bunch`)."""
        return Bunch(**dict(self.kernels))

    def _validate(self):
        # The types of kernels and combine are checked by _parameter_constraints; what is
        # left is the structure of the list.
        kernels = self.kernels
        if not kernels:
            raise TypeError(
                "kernels must be a non-empty list of (channel name, kernel) tuples, got "
                f"{kernels!r}."
            )
        for item in kernels:
            if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str)):
                raise TypeError(
                    f"every entry of kernels must be a (channel name, kernel) tuple; got {item!r}."
                )
        names = [name for name, _ in kernels]
        self._validate_names(names)
        active = []
        for name, kernel in kernels:
            if isinstance(kernel, str) and kernel == "drop":
                continue
            _check_part(kernel, f"the kernel of channel {name!r}")
            active.append((name, kernel))
        if not active:
            raise ValueError("Every channel is dropped; at least one kernel must remain.")
        return active

    # ------------------------------------------------------------------ estimator API
    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Fit a clone of every channel's kernel on that channel of ``X``.

        Parameters
        ----------
        X : MultiChannelContactSets or mapping of str to contact sets
            Training samples.
        y : None
            Ignored.

        Returns
        -------
        self : ChannelKernel
            The fitted kernel.
        """
        active = self._validate()
        X = check_multichannel_contact_sets(X, names=[n for n, _ in active])
        self.kernels_ = [(name, clone(k, safe=False).fit(X[name])) for name, k in active]
        return self

    def _combine(self, mats):
        out = np.array(mats[0], dtype=np.float64)
        for K in mats[1:]:
            K = np.asarray(K, dtype=np.float64)
            if K.shape != out.shape:
                raise ValueError(
                    f"The channel kernels returned matrices of different shapes {out.shape} and "
                    f"{K.shape}."
                )
            if self.combine == "product":
                out *= K
            else:
                out += K
        return out

    def transform(self, X):
        """Combined kernel values between ``X`` and the training samples.

        Parameters
        ----------
        X : MultiChannelContactSets or mapping of str to contact sets
            Samples with (at least) the fitted channels.

        Returns
        -------
        K : ndarray of shape (n_samples, n_train)
            Product or sum of the channel kernels.
        """
        check_is_fitted(self, "kernels_")
        X = check_multichannel_contact_sets(X, names=[n for n, _ in self.kernels_])
        return self._combine([k.transform(X[name]) for name, k in self.kernels_])

    def fit_transform(self, X, y=None):
        """Fit on ``X`` and return the combined training Gram matrix.

        Parameters
        ----------
        X : MultiChannelContactSets or mapping of str to contact sets
            Training samples.
        y : None
            Ignored.

        Returns
        -------
        K : ndarray of shape (n_samples, n_samples)
            Product or sum of the channel Gram matrices.
        """
        self._validate_params()
        active = self._validate()
        X = check_multichannel_contact_sets(X, names=[n for n, _ in active])
        fitted, mats = [], []
        for name, k in active:
            k = clone(k, safe=False)
            if hasattr(k, "fit_transform"):
                mats.append(k.fit_transform(X[name]))
            else:
                mats.append(k.fit(X[name]).transform(X[name]))
            fitted.append((name, k))
        self.kernels_ = fitted
        return self._combine(mats)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = True
        tags.input_tags.two_d_array = False
        tags.transformer_tags.preserves_dtype = ["float64"]
        return tags
