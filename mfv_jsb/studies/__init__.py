"""Scenario files and what is flown from them: schema, scenarios, studies, plant comparison, modes."""
