"""The sensitivity study: its definition, tasks and cache keys, code fingerprints, runners,
the orchestration, the results table and the report."""
