"""`masweep sensitivity`: which inputs matter to a scene's outcome (SALib).

study (the plan, the samples, the runs and the indices) and report (the output files).
"""
