"""Shared helpers of the CAN tests: the plants' DBCs and value strategies from them."""

import cantools
from hypothesis import strategies as st

from afc_hil.can.dbc import PLANT_DBCS

PLANTS = PLANT_DBCS.names()


def signal_values(message: cantools.database.Message, skip=("crc",)) -> st.SearchStrategy[dict]:
    """Random in-range values of every signal of ``message`` (its DBC min/max)."""
    return st.fixed_dictionaries(
        {
            s.name: st.integers(int(s.minimum), int(s.maximum))
            for s in message.signals
            if s.name not in skip
        }
    )

