"""Errors raised at the boundary of the Falling Risk core.

Both are ``ValueError`` subclasses, so code that already catches
``ValueError`` keeps working; the message always names the field and the
offending value.
"""


class InvalidModelError(ValueError):
    """A network, CPT, gait-limit table or model file is not a usable model."""


class InvalidMeasurementError(ValueError):
    """A measurement vector cannot be turned into evidence."""
