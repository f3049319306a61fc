import os

import fml  # noqa: F401  (first: its CPU pin must be in force before torch loads)

os.environ.setdefault("MPLBACKEND", "Agg")
