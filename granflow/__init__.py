"""granflow: granular-flow experiments (hopper discharge, rotating drum) on LIGGGHTS and LAMMPS."""

__version__ = "0.1.0"
