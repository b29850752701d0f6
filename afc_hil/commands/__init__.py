"""Sub-commands of ``afc-hil``: one module each, registered in ``afc_hil.cli.COMMANDS``."""
