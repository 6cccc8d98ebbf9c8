# How the spread of the grain sizes moves the heap (issues 18 and 19): "1.0 +/- 0.2 mm" does
# not say what the +/- is. pile_base.yaml reads it as one standard deviation (0.6-1.4 mm after
# the 2-sd truncation: 19.63 +/- 0.35 deg over three fills, validation/results/pile-reference.json).
# Two narrower readings, both with a source:
#   - issue 18's "a normal distribution truncated at 2 sigma" with the +/- 0.2 mm as that
#     truncation: sd 0.1 mm, 0.8-1.2 mm;
#   - the first author's later drum code (cecilysunday/chrono-isae, sims/setdrum.cpp) draws
#     radii from a normal of sd margin/6, so its "d +/- margin" is 3 sd in diameter:
#     sd 0.2/3 = 0.0667 mm, 0.8-1.2 mm at 3 sd.
# Everything else as pile_base.yaml (mu_s 0.16, mu_r 0.09 on the particle radius).
# Cost: the narrower spreads have no 0.6 mm grains, so the step (80 % of the smallest
# class's Rayleigh time) is longer: about 10 min a point on one core.
#   granflow sweep inputs/validation/pile_grains.yaml --out runs
name: pile-grains
description: the heap against the spread of the grain sizes (sd 0.2, 0.1, 0.067 mm)
base: pile_base.yaml
points:
  - {run.seed: 201, particles.normal.sd: 0.0001}
  - {run.seed: 202, particles.normal.sd: 0.0001}
  - {run.seed: 201, particles.normal.sd: 6.67e-5, particles.normal.truncate: 3.0}
  - {run.seed: 202, particles.normal.sd: 6.67e-5, particles.normal.truncate: 3.0}
slurm:
  time: "01:00:00"
