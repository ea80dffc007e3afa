"""Section law and skin mass of the spar model (``structure.model = "spar"``, issue 12).

* torsion ``GJ = G_s J_s + G c t^3 / 3`` (tube, thin skin), flapwise ``EI = E_s I_s + D c`` with
  ``D = E t^3 / (12 (1 - nu^2))``; skin = ``wing.structure.plate``, spar = ``wing.structure.spar``;
* in the skin's plane (axial, chordwise shear, edgewise bending) the skin acts with its membrane
  stiffness ``E t c``, ``5/6 G t c``, ``E t c^3 / 12`` beside the tube's ``E_s A_s``,
  ``G_s A_s / 2``, ``E_s I_s``; the axial stiffness enters scaled by :data:`AXIAL_STIFFNESS_FACTOR`;
* the spar's mass is on its axis (beam section), the skin's in the ribs (mid-chord centroid).
"""
from __future__ import annotations

import math

import numpy as np

from .section import plate_shear_modulus, spar_tube

# The spar's axial stiffness in the beam section is E A times this factor. The tube's E A
# (1.7e6 N for a 6/4 mm carbon tube) is ~900 x its bending stiffness per element (E A h^2 / E I)
# and puts Newton's round-off floor above the default tolerance (modified Newton at 1e-4 fails
# on the film wing, exudyn-notes 4); 1 % of it still keeps the first axial mode ~10 x above the
# first torsion mode, and axial strains of ~1e-4 under the wing's centrifugal load change the
# default case's mean load cells by < 0.2 % (measured, docs/validation.md).
AXIAL_STIFFNESS_FACTOR = 0.01
_GAUSS = np.polynomial.legendre.leggauss(6)


def chord_at(cfg, y_m) -> np.ndarray:
    """Local chord (m) of the planform at span stations ``y_m`` from the root (the leading edge is
    the spar's straight line x = 0: :meth:`SparWing.check_config`)."""
    return np.asarray(cfg.wing.shape.chord(np.asarray(y_m, float)), float)


def tube_stiffness(spar) -> np.ndarray:
    """(6,) diagonal section stiffness ``(E A, G A/2, G A/2, G J, E I, E I)`` of the tube
    ``spar`` (``wing.structure.spar``) alone, J = 2 I, without :data:`AXIAL_STIFFNESS_FACTOR`;
    zeros without a tube. The tube part of :func:`section_stiffness`, and the ANCF wing's LE tube
    (ancf_spar), so both models carry the same tube."""
    tube = spar_tube(spar)
    a_s, i_s = (tube.area, tube.second_moment) if tube is not None else (0.0, 0.0)
    e, g = spar.youngs_modulus_pa, spar.shear_modulus_pa
    return np.array([e * a_s, 0.5 * g * a_s, 0.5 * g * a_s, g * 2.0 * i_s, e * i_s, e * i_s])


def section_stiffness(cfg, chord) -> np.ndarray:
    """(m, 6) diagonal beam-section stiffness ``(EA, kGA_y, kGA_z, GJ, EI_flap, EI_edge)`` of the
    spar model at local chords ``chord`` (module docstring: the issue's law for GJ and EI_flap):
    :func:`tube_stiffness` plus the skin's."""
    p = cfg.wing.structure.plate
    k = tube_stiffness(cfg.wing.structure.spar)
    c = np.atleast_1d(np.asarray(chord, float))
    t, e = p.thickness_m, p.youngs_modulus_pa
    g = plate_shear_modulus(p)
    d = e * t ** 3 / (12.0 * (1.0 - p.poisson_ratio ** 2))
    ea = (k[0] + e * t * c) * AXIAL_STIFFNESS_FACTOR
    ga = k[1] + (5.0 / 6.0) * g * t * c
    gj = k[3] + g * c * t ** 3 / 3.0
    ei_flap = k[4] + d * c
    ei_edge = k[5] + e * t * c ** 3 / 12.0
    return np.stack([ea, ga, ga, gj, ei_flap, ei_edge], -1)


def skin_piece(cfg, a, b, s_ref):
    """Mass, first moments and second-moment matrix ``int r r^T dm`` of the skin between span
    stations ``a`` and ``b`` (root axes: x chord from the LE, u = s - s_ref along the span, z
    normal), Gauss quadrature along the span (the local chord may vary), exact across it."""
    p = cfg.wing.structure.plate
    rt, t = p.density_kg_m3 * p.thickness_m, p.thickness_m
    xg, wg = _GAUSS
    s = 0.5 * (a + b) + 0.5 * (b - a) * xg
    wq = 0.5 * (b - a) * wg
    c = chord_at(cfg, s)
    u = s - s_ref
    m = rt * np.sum(wq * c)
    s1 = rt * np.array([np.sum(wq * c * c / 2.0), np.sum(wq * u * c), 0.0])
    ixx, iuu, ixu = rt * np.sum(wq * c ** 3 / 3.0), rt * np.sum(wq * u * u * c), rt * np.sum(wq * u * c * c / 2.0)
    izz = rt * np.sum(wq * c * t * t / 12.0)
    return m, s1, np.array([[ixx, ixu, 0.0], [ixu, iuu, 0.0], [0.0, 0.0, izz]])


def first_frequency_estimate(cfg) -> float:
    """Lower of the uncoupled clamped first bending and torsion frequencies (Hz) of the uniform
    spar-and-skin section: the frequency the stiffness-proportional damping is matched at."""
    w = cfg.wing
    L, c = w.half_span_m, w.chord_m
    k6 = section_stiffness(cfg, c)[0]
    p, sp = w.structure.plate, w.structure.spar
    tube = spar_tube(sp)
    ms = sp.density_kg_m3 * tube.area if tube is not None else 0.0
    js = sp.density_kg_m3 * 2.0 * tube.second_moment if tube is not None else 0.0
    mk = p.density_kg_m3 * p.thickness_m * c
    fb = 1.875104069 ** 2 / (2.0 * math.pi * L * L) * math.sqrt(k6[4] / (mk + ms))
    ft = 1.0 / (4.0 * L) * math.sqrt(k6[3] / (mk * c * c / 3.0 + js))
    return min(fb, ft)
