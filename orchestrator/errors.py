"""User errors: reported by the CLI as one line, without a traceback."""


class UserError(Exception):
    """Bad input from the user (a file, a variable, an option): the message says which."""
