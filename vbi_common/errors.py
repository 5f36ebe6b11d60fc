"""The one exception type for bad user input (parameters, files, scenario fields)."""


class InputError(ValueError):
    """Bad input from a user: the message names the field (or file and line) and the allowed range.

    The command line turns it into a one-line ``error: ...`` message and exit code 2; the FMU facades
    log it and fail instantiation or initialisation.
    """


class PlausibilityWarning(UserWarning):
    """Input that is valid but probably not what was meant (a PGA of 100 g, a resampling that removes
    most of a record, a run longer than its earthquake record). The run goes on; the command line
    prints ``warning: <message>`` on one line on stderr."""
