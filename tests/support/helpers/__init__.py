"""Helpers of the tests that compute nothing the tests check against: small studies to run
(``tiny_study``, ``studies``) and a TOML writer for damaged inputs (``toml_writer``)."""
