"""pytest configuration shared by the test suite and the doctests of the package."""

import os

# Figures are written to files only; never try to open a window.
os.environ.setdefault("MPLBACKEND", "Agg")

# The deep fuzz run (tests/test_fuzz.py reads max_examples from the loaded profile):
#   python -m pytest tests/test_fuzz.py --hypothesis-profile=deep
try:
    from hypothesis import HealthCheck, settings
except ImportError:  # hypothesis is a test extra; the doctests of the package run without it
    pass
else:
    settings.register_profile(
        "deep",
        max_examples=10_000,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
