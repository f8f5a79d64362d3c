"""Samples with several named contact sets (channels), beside :class:`~skcontact.ContactSets`.

A scene often has more than one set of contacts: the hand-object and the object-table
contacts of a grasp, or the contacts of a block with each of its neighbours.
:class:`MultiChannelContactSets` holds one :class:`~skcontact.ContactSets` per channel name,
all with the same number of samples, and indexes all channels together, so cross-validation
hands every channel's kernel a view of its own dataset (and its Gram cache keeps working).
The kernel that uses it is :class:`skcontact.kernels.ChannelKernel`.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np

from ._contact_sets import ContactSets, check_contact_sets
from ._contact_views import _SampleRows

__all__ = ["MultiChannelContactSets", "check_multichannel_contact_sets"]


class MultiChannelContactSets(_SampleRows):
    """Samples made of several named contact sets (channels).

    Sample ``i`` is the collection ``{name: channels[name][i] for name in names}``. Every
    channel is a :class:`~skcontact.ContactSets` with the same number of samples; channels may
    have different numbers of features per contact.

    Indexing follows :class:`~skcontact.ContactSets`: ``X["hand"]`` is a channel,
    ``X[i]`` (an integer) is sample ``i`` as a dict ``{name: (n_i, d) array}``, and a slice,
    integer array or boolean mask returns a new ``MultiChannelContactSets`` whose channels
    are the corresponding views (they keep their ``source`` and global row ``indices``).
    Since the container has ``shape == (n_samples,)``, scikit-learn's
    :func:`~sklearn.utils._safe_indexing`, cross-validation splitters and ``GridSearchCV``
    index it like an array.

    Parameters
    ----------
    channels : mapping of str to contact sets
        Channel name -> a ``ContactSets``, a list of ``(n_i, d)`` arrays or a NaN-padded
        ``(n_samples, max_n, d)`` array (converted with
        :func:`~skcontact.utils.check_contact_sets`). At least one channel; all with the same
        number of samples. The channel order is kept.

    Attributes
    ----------
    channels : mapping of str to ContactSets
        Read-only view of the channels.
    names : tuple of str
        Channel names, in order.

    See Also
    --------
    skcontact.kernels.ChannelKernel : One kernel per channel, multiplied or added.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact import MultiChannelContactSets
    >>> hand = [np.zeros((2, 6)), np.ones((3, 6)), np.zeros((1, 6))]
    >>> table = [np.zeros((4, 3)), np.zeros((0, 3)), np.ones((2, 3))]
    >>> X = MultiChannelContactSets({"hand": hand, "table": table})
    >>> len(X), X.names, X["table"].counts.tolist()
    (3, ('hand', 'table'), [4, 0, 2])
    >>> view = X[[2, 0]]
    >>> view["hand"].indices.tolist(), view["hand"].source == X["hand"].source
    ([2, 0], True)
    >>> sorted(X[1])
    ['hand', 'table']
    """

    # Keep NumPy from treating the container as an array-like in mixed operations.
    __array_priority__ = -1

    def __init__(self, channels):
        if isinstance(channels, MultiChannelContactSets):
            channels = channels.channels
        if not isinstance(channels, Mapping):
            raise TypeError(
                "channels must be a mapping of channel name -> contact sets, got "
                f"{type(channels).__name__}."
            )
        if not channels:
            raise ValueError("channels must hold at least one channel.")
        out = {}
        n = None
        first = None
        for name, sets in channels.items():
            if not isinstance(name, str):
                raise TypeError(f"channel names must be strings, got {name!r}.")
            sets = check_contact_sets(sets, name=f"channel {name!r}")
            if n is None:
                n, first = len(sets), name
            elif len(sets) != n:
                raise ValueError(
                    f"channel {name!r} has {len(sets)} samples but channel {first!r} has {n}; "
                    "every channel needs one contact set per sample."
                )
            out[name] = sets
        self._channels = out

    @classmethod
    def _from_validated(cls, channels):
        obj = cls.__new__(cls)
        obj._channels = channels
        return obj

    # ------------------------------------------------------------------ properties
    @property
    def channels(self):
        """Read-only mapping of channel name -> :class:`~skcontact.ContactSets`."""
        return MappingProxyType(self._channels)

    @property
    def names(self):
        """Channel names, in order."""
        return tuple(self._channels)

    @property
    def n_samples(self):
        """Number of samples."""
        return len(next(iter(self._channels.values())))

    def __len__(self):
        return self.n_samples

    def __contains__(self, name):
        return name in self._channels

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]

    def __repr__(self):
        parts = ", ".join(
            f"{name!r}: d={sets.n_features}, mean {sets.counts.mean() if len(sets) else 0:.1f} "
            "contacts"
            for name, sets in self._channels.items()
        )
        return f"MultiChannelContactSets(n_samples={len(self)}, {{{parts}}})"

    # ------------------------------------------------------------------ indexing
    def __getitem__(self, key):
        if isinstance(key, tuple):
            if len(key) == 2 and key[1] is Ellipsis:
                key = key[0]
            else:
                raise IndexError("MultiChannelContactSets supports only X[key] or X[key, ...].")
        if isinstance(key, str):
            try:
                return self._channels[key]
            except KeyError:
                raise KeyError(
                    f"no channel {key!r}; the channels are {list(self._channels)}."
                ) from None
        if isinstance(key, numbers.Integral) and not isinstance(key, bool | np.bool_):
            return {name: sets[key] for name, sets in self._channels.items()}
        return self._from_validated({name: sets[key] for name, sets in self._channels.items()})

    def take(self, rows):
        """Return the samples at positions ``rows`` (views in every channel).

        Parameters
        ----------
        rows : array-like of int
            Positions (may repeat, any order).

        Returns
        -------
        MultiChannelContactSets
            The selected samples.
        """
        rows = np.asarray(rows, dtype=np.int64)
        return self._from_validated({n: s.take(rows) for n, s in self._channels.items()})


def check_multichannel_contact_sets(X, *, names=None, name="X"):
    """Validate multi-channel input and convert it to :class:`MultiChannelContactSets`.

    Parameters
    ----------
    X : MultiChannelContactSets or mapping of str to contact sets
        The samples.
    names : iterable of str, default=None
        Channels that must be present.
    name : str, default="X"
        Name used in error messages.

    Returns
    -------
    MultiChannelContactSets
        ``X`` itself if it already is one.

    Raises
    ------
    TypeError
        If ``X`` is neither a ``MultiChannelContactSets`` nor a mapping.
    ValueError
        If a required channel is missing or the channels disagree in length.

    Examples
    --------
    >>> import numpy as np
    >>> from skcontact.kernels import check_multichannel_contact_sets
    >>> X = check_multichannel_contact_sets({"hand": [np.zeros((1, 3))]}, names=["hand"])
    >>> X.names
    ('hand',)
    """
    if isinstance(X, ContactSets) or not isinstance(X, MultiChannelContactSets | Mapping):
        raise TypeError(
            f"{name} must be a MultiChannelContactSets or a mapping of channel name -> contact "
            f"sets, got {type(X).__name__}."
        )
    if not isinstance(X, MultiChannelContactSets):
        X = MultiChannelContactSets(X)
    if names is not None:
        missing = [n for n in names if n not in X]
        if missing:
            raise ValueError(f"{name} has no channel {missing[0]!r}; its channels are {X.names}.")
    return X
