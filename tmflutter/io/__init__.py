"""Files: atomic writes, TOML and text, directory locks, the HDF5 schemas, the study cache
entries and the shipped models."""
