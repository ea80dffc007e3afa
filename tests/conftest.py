"""Test session set-up: Exudyn's compiled module chosen as exuflap chooses it.

Test modules import exudyn directly; the first import decides the module for the whole pytest
process. Importing exuflap.rig first makes it exuflap's choice (exuflap.rig.exudyn_module), as in
the CLI subprocesses that some tests compare against byte for byte.
"""
import exuflap.rig  # noqa: F401
