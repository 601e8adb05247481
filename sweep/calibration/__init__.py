"""`masweep calibrate`: fit a campaign's uncertain constants to measured trajectories.

data (the CSV files), misfit (the deviance), estimate (design, search, emulator, profile
intervals), problem (the campaign's scenes at trial values), report (the output files).
docs/calibration.md describes the estimator and why it was chosen.
"""
