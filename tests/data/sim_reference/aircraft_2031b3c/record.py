"""Record the reference of tests/test_dyn_aircraft_pass.py: ``python -m
tests.data.sim_reference.aircraft_2031b3c.record OUT.npz`` from the repository root (on main at
2031b3c it wrote trajectories.npz)."""

import sys

import numpy as np

from tests.test_dyn_aircraft_pass import AIRCRAFT, fly

np.savez(sys.argv[1], **{key: fly(path)[0] for key, path in AIRCRAFT.items()})
