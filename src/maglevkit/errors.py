"""The project's user-facing error type."""


class MaglevError(ValueError):
    """Bad input from a user: the message names the parameter, the value and what is allowed.

    The ``maglev`` command prints the message as one line and exits with status 2.
    """
