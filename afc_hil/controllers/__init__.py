"""Control laws of both papers, registered by id in ``CONTROLLERS``.

Importing this package imports every sub-package, which registers its controllers.
"""

import pkgutil
from importlib import import_module

from .base import CONTROLLERS, Controller, Reference, register_controller

for _info in pkgutil.iter_modules(__path__):  # every sub-package is a plant's laws (no list names them)
    if _info.ispkg:
        import_module(f"{__name__}.{_info.name}")

__all__ = ["CONTROLLERS", "Controller", "Reference", "register_controller"]
