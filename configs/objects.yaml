# The built-in object set (graspflow objects). Holds exactly the defaults of
# graspflow::sim::ObjectSetConfig (a test checks it).
seed: 0
# The last unseen_per_category instances of each category are held out for benchmarks.
instances_per_category: 20
unseen_per_category: 2
density_kg_m3: 150  # ACRONYM's
friction: 1
categories: [mug, hammer, bottle, box, cylinder, scissors, spatula, fork, pan, bowl]
