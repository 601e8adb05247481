"""masweep physics: the Maurice-Courtney (1994) collision model and its milling-time evolution.

All functions take and return SI units.  Equation numbers refer to
D. R. Maurice and T. H. Courtney, Metall. Mater. Trans. A 25 (1994) 147-158;
`docs/model.md` maps every equation to its function.
"""

MODEL_VERSION = "0.1.0"
