# The rolling kinematics on the pile (issues 18, 19): the main heap of pile_reference.yaml
# (pile_base.yaml, seed 201) on LAMMPS with the reference code's rolling torque
# mu_r F_n (s_i x u) in granflow's plugin (pair_style rolling/chrono), once with the
# reference's kinematics (u along the spins' contact-point velocity: chrono) and once with the
# relative rotation CDT takes (chrono-relative); everything else the same, so the difference
# between the two is the kinematics alone. A third point is LAMMPS' own SDS rolling spring at
# the same mapped mu_r. LIGGGHTS' CDT read 19.6 +/- 0.35 deg on this heap (three fills).
#   make pile      (granflow sweep inputs/validation/pile_rolling.yaml --out runs)
name: pile-rolling
description: the main heap with the reference code's rolling torque, its kinematics and CDT's, on LAMMPS
base: pile_base.yaml
points:
  - {engine: lammps, material.rolling_model: chrono}
  - {engine: lammps, material.rolling_model: chrono-relative}
  - {engine: lammps, material.rolling_model: sds}
slurm:
  time: "04:00:00"
