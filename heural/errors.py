"""The one exception type for bad input (SPEC section 8).

Anything a user can get wrong (a config value, a map, a dataset file, a checkpoint) raises
`ConfigError` with a one-line message that says what is wrong, where, and what is allowed.
The command-line entry points print that line and exit with code 2.
"""


class ConfigError(ValueError):
    """A bad config value or input file; its message is the one line the user sees."""
