"""Public utilities: input validation for contact sets."""

from ._contact_sets import check_contact_sets

__all__ = ["check_contact_sets"]
