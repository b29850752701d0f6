"""Control laws of both papers, registered by id in ``CONTROLLERS``.

Importing this package imports every sub-package, which registers its controllers.
"""

from importlib import import_module

from .base import CONTROLLERS, Controller, Reference, register_controller

_SUBPACKAGES = ("rotary_pendulum", "tank", "ballbeam", "cartpole")

for _name in _SUBPACKAGES:
    import_module(f"{__name__}.{_name}")

__all__ = ["CONTROLLERS", "Controller", "Reference", "register_controller"]
