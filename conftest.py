"""pytest configuration shared by the test suite and the doctests of the package."""

import os

# Figures are written to files only; never try to open a window.
os.environ.setdefault("MPLBACKEND", "Agg")
