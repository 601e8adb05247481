"""masweep physics: the Maurice-Courtney (1994) collision model and its milling-time evolution.

All functions take and return SI units.  Equation numbers refer to
D. R. Maurice and T. H. Courtney, Metall. Mater. Trans. A 25 (1994) 147-158;
`docs/model.md` maps every equation to its function.
"""

#: Part of every scene id (model.config.scene.Scene.digest): change it with any change that alters
#: results, so that resumed campaigns never mix the output of two models.
MODEL_VERSION = "0.6.8"
