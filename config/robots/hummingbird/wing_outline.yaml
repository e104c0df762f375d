# Wing outline of the hummingbird-style robot (config/robots/hummingbird.yaml), one wing.
# Illustrative numbers in the style of published at-scale hummingbird robots (about 12 g, wing
# length about 7 cm, aspect ratio about 3, flapping near 30 Hz with a large stroke); they are not any
# published robot's measured geometry. Strip table made by flap_sim.studies.outline:
#   python -m flap_sim.studies.outline config/robots/hummingbird/wing_outline.yaml config/robots/hummingbird/wing.csv
outline:
  length: 0.070        # m, leading edge from the hinge to the tip
  chord_max: 0.025     # m
  tip_exponent: 4.0    # 1: chord = chord_max sqrt(1 - (x/length)^4)
  strips: 30           # 1
