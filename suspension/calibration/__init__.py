"""Calibration from measurements: one vehicle's parameters and a fleet's scatter (the
Gamma laws' means and dispersions) from four-post-rig FRFs, and their report."""
