"""The aircraft and its data: table generator, tables, atmosphere, units, the reduced model."""
