"""The installed package version (bottom layer: imports nothing of rfpt_jax)."""

from importlib import metadata


def package_version() -> str:
    """The version of the installed ``rfpt-jax`` distribution (``"unknown"`` when not installed)."""
    try:
        return metadata.version("rfpt-jax")
    except metadata.PackageNotFoundError:
        return "unknown"
