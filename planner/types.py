"""The array aliases of wireplan's annotations (one place, imported everywhere)."""

import numpy as np
from numpy.typing import NDArray

#: A float64 array of any shape; the docstring of each function gives shape and units.
FloatArray = NDArray[np.float64]
#: An index array (numpy's platform integer).
IndexArray = NDArray[np.intp]

__all__ = ["FloatArray", "IndexArray"]
