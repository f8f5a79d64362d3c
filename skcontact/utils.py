"""Public utilities: input validation for contact sets and multi-channel samples."""

from ._contact_sets import check_contact_sets
from ._multichannel import check_multichannel_contact_sets

__all__ = ["check_contact_sets", "check_multichannel_contact_sets"]
