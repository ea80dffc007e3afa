"""Exudyn builders of the rig: stand, joints, wing models, solver.

Importing the package selects Exudyn's compiled module (:mod:`exuflap.rig.exudyn_module`)
before any of its modules imports exudyn.
"""
from . import exudyn_module

exudyn_module.select()
