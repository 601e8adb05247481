"""Mill kinematics: what the knobs millers set give the collision model.

One module per mill type turns speed, geometry and ball charge into the impact velocity
(and its spread), the impact angle and the collision frequency; `charge` holds the rules
shared by all three (ball count, powder coating, vial fill); `speeds` turns a distribution
of impact speeds into the samples the engine draws, and `angles` one of impact angles into
the caught collisions' mean zone and drawn angles.  docs/model.md section 5 gives each
model's equations, sources, assumptions and validity range.
"""
