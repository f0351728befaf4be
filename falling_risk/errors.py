"""Errors and warnings raised at the boundary of the Falling Risk core.

Every error about input from outside (a model file, a reading, a config, a
dataset) is an :class:`InvalidInputError`, a ``ValueError`` subclass, so
code that already catches ``ValueError`` keeps working; the message always
names the field and the offending value. The command line reports these in
one line, without a traceback; any other exception is a bug.
"""


class InvalidInputError(ValueError):
    """Input from outside the program cannot be used; the message names the file, field and value."""


class InvalidModelError(InvalidInputError):
    """A network, CPT, gait-limit table or model file is not a usable model."""


class InvalidMeasurementError(InvalidInputError):
    """A measurement vector cannot be turned into evidence."""


class RoundedTableWarning(UserWarning):
    """A CPT read from a file missed summing to 1 only by rounding, and was renormalised.

    Another BN tool may write probabilities with few digits (pyAgrum writes 6
    significant digits); the message names the node and the largest
    deviation of a column sum from 1.
    """
