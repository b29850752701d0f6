"""The Python emulators: one module per plant, each registered by plant name.

Importing this package registers the ``"python"`` plant back end.
"""

from importlib import import_module

from afc_hil.registry import Registry

from ..plant import PLANT_BACKENDS

#: Python models by plant name ("RotaryPendulum", ...): classes of PythonPlant.
PYTHON_MODELS: Registry = Registry("Python plant model")

_MODULES = ("rotary_pendulum", "tank_process", "ball_beam", "cart_pole")


@PLANT_BACKENDS.register("python")
def python_plant(name: str, **options):
    """The Python emulator of plant ``name``."""
    _load()
    return PYTHON_MODELS.get(name)(**options)


def _load() -> None:
    for module in _MODULES:
        import_module(f"{__name__}.{module}")
