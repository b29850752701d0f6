"""The Python emulators: one module per plant, found by the plant's name.

Plant ``Name``'s emulator is the module ``plant_emulators.models.<snake_case(Name)>``
(``BallBeam`` -> ``ball_beam``), imported on first use; it registers its class in
``PYTHON_MODELS`` under the plant's name. No list names the plants: a module on this package's
``__path__`` is a plant (``base`` holds the common part).

Importing this package registers the ``"python"`` plant back end.
"""

from afc_hil.profiles import ModuleTable
from afc_hil.registry import Registry

from ..plant import PLANT_BACKENDS

#: Python models by plant name ("RotaryPendulum", ...): classes of PythonPlant, each registered
#: by its own module when that module is imported.
PYTHON_MODELS: Registry = Registry("Python plant model")

#: The emulator modules of this package, by plant name.
MODEL_MODULES = ModuleTable(__name__, "Python plant model", helpers=("base",))


@PLANT_BACKENDS.register("python")
def python_plant(name: str, **options):
    """The Python emulator of plant ``name`` (its module imported on first use)."""
    return python_model(name)(**options)


def python_model(name: str) -> type:
    """The PythonPlant class of plant ``name``; UnknownNameError lists the emulators there are."""
    if name not in PYTHON_MODELS:
        MODEL_MODULES.module(name)  # imports it (it registers itself) or lists the known ones
    return PYTHON_MODELS.get(name)
