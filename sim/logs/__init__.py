"""Log formats: the MCAP flight log (schema, writer, reader) and the run summary."""
