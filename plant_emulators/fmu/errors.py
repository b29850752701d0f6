"""Errors of the FMU back end."""


class FmuFileError(ValueError):
    """A ``.fmu`` file is missing, corrupt, or its variables do not match the plant's table.

    The message names the file and what is wrong.
    """
