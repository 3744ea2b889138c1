"""Shipped propeller models and their blade variants (TOML): package data, installed as
``tmflutter.propeller_models``; see ``tmflutter.io.shipped``."""
