"""Shipped pylon and aircraft models and the parameter files they are built from: package data,
installed as ``tmflutter.aircraft_models``; see ``tmflutter.io.shipped``."""
