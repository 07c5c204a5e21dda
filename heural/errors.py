"""The one exception type for bad input (docs/model.md, Bad input and reproducibility).

Anything a user can get wrong (a config value, a map, a dataset file, a checkpoint) raises
`ConfigError` with a one-line message that says what is wrong, where, and what is allowed.
The command-line entry points print that line and exit with code 2: `OneLineParser` for
their arguments, `exit_code` for what they then do.
"""

import argparse
import sys
from collections.abc import Callable


class ConfigError(ValueError):
    """A bad config value or input file; its message is the one line the user sees."""


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one `error: ` line and exit code 2."""

    def error(self, message: str):
        print(f"error: {message} (see --help)", file=sys.stderr)
        raise SystemExit(2)


def exit_code(action: Callable[[], object]) -> int:
    """Run `action`: 0, or 2 after one `error: ` line for a ConfigError or a file that cannot be read or written."""
    try:
        action()
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"error: {err.filename}: {err.strerror}" if err.filename else f"error: {err}", file=sys.stderr)
        return 2
    return 0
