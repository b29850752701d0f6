"""Controllers of the cart-pole of [H13]: ``cartpole_dfls`` (models.md D).

Importing this package registers them.
"""

from .dfls import CartPoleDfls
from .params import DflsParams, h13_input_gain
from .readings import CORRECTED, PRINTED, Corrections

__all__ = ["CORRECTED", "PRINTED", "CartPoleDfls", "Corrections", "DflsParams", "h13_input_gain"]
