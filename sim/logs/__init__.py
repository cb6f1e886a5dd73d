"""Log formats: the MCAP flight log (schema, writer, reader) and the run summary."""

from .files import sweep_stale  # standard library only: cheap for every importer

__all__ = ["sweep_stale"]
