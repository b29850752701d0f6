"""The default FMU folder: ``$AFC_HIL_FMU_DIR`` if set, else ``~/.cache/afc-hil/fmus``.

Apart from :mod:`.locate` (which finds or builds an FMU in it) so that what only needs the
folder (the session writer's native helper, :mod:`afc_hil.sessions.native_records`) imports
neither fmpy nor numpy.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["FMU_DIR_ENV", "default_fmu_dir"]

#: Environment variable that overrides the default FMU folder.
FMU_DIR_ENV = "AFC_HIL_FMU_DIR"


def default_fmu_dir() -> Path:
    """``$AFC_HIL_FMU_DIR`` if set (and not empty), else ``~/.cache/afc-hil/fmus``."""
    env = os.environ.get(FMU_DIR_ENV, "").strip()
    return Path(env).expanduser() if env else Path.home() / ".cache" / "afc-hil" / "fmus"
