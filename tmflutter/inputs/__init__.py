"""Inputs: validated, frozen dataclasses read from TOML — propeller, identification settings,
blade variants, the pylon model — and the ``Case`` that bundles a configuration with an operating
point."""
