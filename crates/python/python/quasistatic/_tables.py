"""Tables: pandas DataFrames when pandas is installed, dicts of NumPy arrays otherwise."""

from __future__ import annotations

from typing import Any, Dict, Mapping, Optional

import numpy as np


def table(columns: Mapping[str, Any], attrs: Optional[Mapping[str, Any]] = None):
    """A DataFrame of ``columns`` (in their order) with ``attrs``, or without pandas a dict of
    NumPy arrays (``attrs`` then dropped)."""
    try:
        import pandas as pd
    except ImportError:
        return {k: np.asarray(v) for k, v in columns.items()}
    df = pd.DataFrame({k: list(v) for k, v in columns.items()})
    if attrs:
        df.attrs.update(attrs)
    return df
