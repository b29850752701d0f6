"""Control laws of both papers, registered by id in ``CONTROLLERS``.

Importing this package imports every sub-package, which registers its controllers.
"""

from importlib import import_module

from .base import CONTROLLERS, Controller, Reference, register_controller

_SUBPACKAGES = ("rotary_pendulum", "tank", "ballbeam", "cartpole")

for _name in _SUBPACKAGES:
    try:
        import_module(f"{__name__}.{_name}")
    except ModuleNotFoundError as exc:  # a sub-package not written yet
        if exc.name != f"{__name__}.{_name}":
            raise

__all__ = ["CONTROLLERS", "Controller", "Reference", "register_controller"]
