"""Errors of the corrsim orchestration layer."""

from contact.errors import InputError


class ConfigError(InputError):
    """An invalid study or case configuration (unknown key, missing section, non-physical value)."""
