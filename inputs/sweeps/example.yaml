# A small hopper sweep: 2 frictions x 2 orifices,
# each run twice with different seeds -> (2 x 2) x 2 = 8 points.
#   granflow sweep inputs/sweeps/example.yaml --out runs --jobs 2
#   granflow sweep inputs/sweeps/example.yaml --out runs --executor slurm --dry-run
name: hopper-friction
description: sliding friction and orifice size against discharge rate
base:                      # a scene mapping, or a scene file in this folder (e.g. my_hopper.yaml)
  name: sweep-hopper
  material:
    youngs_modulus: 5.0e6  # Pa (softened)
    poisson_ratio: 0.3
    density: 2500          # kg/m^3
    restitution: 0.5
    friction: 0.5
  particles:
    diameter: 0.004        # m
    count: 300
  geometry:
    kind: hopper
    silo_diameter: 0.04    # m
    orifice_diameter: 0.016
  run:
    seed: 7
    discharge: {duration: 0.5}
grid:                      # cartesian product of these lists
  material.friction: [0.3, 0.6]
  geometry.orifice_diameter: [0.014, 0.018]
repeats: 2                 # 2 distinct run.seed values derived from run.seed
slurm:
  time: "00:20:00"         # per point
  max_concurrent: 4        # array throttle (%4)
  # partition: short
  # account: my-project
  # extra: ["#SBATCH --mem=2G"]
  # modules: [openmpi]     # "module load" lines on the compute nodes
  # python: /shared/granflow/.venv/bin/python
