"""The error of a command given bad input: `./spfp` prints its message after the command's name and exits 2."""


class UsageError(Exception):
    """Bad input on the command line (exit code 2); the message names what was wrong."""
