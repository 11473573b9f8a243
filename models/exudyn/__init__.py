"""Exudyn builders: shafts (beam, modal, ANCF), mesh user functions, sensors, outputs.

The main entry points (:mod:`models.exudyn.build` describes the models); ``exudyn`` itself is
imported only inside the functions that use it.
"""

from models.exudyn.analyses import exudyn_natural_frequencies, exudyn_periodic_system
from models.exudyn.builder import build_exudyn_gearbox, new_system
from models.exudyn.handle import ExudynGearbox
from models.exudyn.simulate import simulate_exudyn
from models.exudyn.static import static_initial_state

__all__ = [
    "ExudynGearbox",
    "build_exudyn_gearbox",
    "exudyn_natural_frequencies",
    "exudyn_periodic_system",
    "new_system",
    "simulate_exudyn",
    "static_initial_state",
]
