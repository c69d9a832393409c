"""Every test composes configs with the typed schema registered (scripts import it too)."""

import driving.training.schema  # noqa: F401
