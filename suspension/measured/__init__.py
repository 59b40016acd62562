"""Measured data in: test-drive records (CSV, NetCDF, MDF4), road profiles (CSV,
OpenCRG) and their ISO 8608 class, four-post-rig frequency responses (UFF 58, NetCDF)."""
