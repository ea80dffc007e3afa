"""The wing models of this package, found by name: a new model is one new module here.

Every module of ``exuflap.rig.wings`` is imported once (pkgutil); each :class:`WingModel`
subclass that defines its own ``name`` there is a model (``structure.model = name``). The
names must equal ``config.STRUCTURE_MODELS`` minus ``"none"`` (tests/test_wings.py fails if not).
Modules named ``*_kernels`` are left out: they are a model's compiled twins (numba, the
optional extra), which that model imports only when ``aero.kernel = "compiled"`` asks for them.
"""
from __future__ import annotations

import functools
import importlib
import pkgutil

from ...errors import UserError
from .base import WingModel, mount_root

_PACKAGE = __name__.rpartition(".")[0]
COMPILED_SUFFIX = "_kernels"


@functools.lru_cache(maxsize=None)
def models() -> dict:
    """``{name: class}`` of every wing model of the package, in module order."""
    package = importlib.import_module(_PACKAGE)
    found = {}
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda i: i.name):
        if info.name.endswith(COMPILED_SUFFIX):
            continue
        module = importlib.import_module(f"{_PACKAGE}.{info.name}")
        for obj in vars(module).values():
            if (isinstance(obj, type) and issubclass(obj, WingModel) and obj.__module__ == module.__name__
                    and "name" in obj.__dict__):
                if obj.name in found:
                    raise RuntimeError(f"two wing models named {obj.name!r}: {found[obj.name].__qualname__} "
                                       f"and {obj.__qualname__}")
                found[obj.name] = obj
    return found


def model_names() -> tuple:
    return tuple(models())


def model_class(name: str):
    """The class of wing model ``name``; UserError (key ``structure.model``) naming the models."""
    found = models()
    if name not in found:
        allowed = ", ".join(f"'{m}'" for m in found)
        raise UserError(f"'{name}' is not a wing model; allowed values: {allowed}", key="structure.model")
    return found[name]


def add_wing(mbs, cfg, side: int, root_body: int, root_local_HT, strip_y, *, model=None, gravity=True,
             **model_options) -> WingModel:
    """Add one wing clamped to ``root_body`` and return it (the rig's wing factory).

    Args:
        mbs: Exudyn MainSystem (before ``Assemble``).
        cfg: the run configuration (wing geometry and structure, ``cfg.structure``).
        side: +1 right wing (span along +y of the root frame), -1 left wing (span along -y of the
            same root-frame convention: the mirror image in the root frame's x-z plane).
        root_body: object number of the rigid body (or ground) the wing root is clamped to.
        root_local_HT: 4x4 pose of the wing root frame (origin at the root LE, x chord LE->TE,
            z plate normal up) in ``root_body``'s local frame.
        strip_y: (n,) spanwise stations 0..half_span (distance from the root-frame origin along
            the span) where sections are read and strip loads applied.
        model: a wing model name (default ``cfg.structure.model``).
        gravity: add the wing's weight (``cfg.structure.gravity_m_s2`` along global -z).
        model_options: the model's own construction options (e.g. ``beam_node`` of 'beam').

    The wing starts in its undeformed shape with the rigid-body velocity of the root body's
    initial state (so a root body spinning at t=0 carries the wing with it).
    """
    cls = model_class(cfg.structure.model if model is None else model)
    return cls(mbs, cfg, side, mount_root(mbs, root_body, root_local_HT), strip_y, gravity=gravity,
               **model_options)


def clamped_frequencies(cfg, model: str, n: int = 6) -> list:
    """Lowest ``n`` natural frequencies of one wing of ``model`` clamped at its root, labelled:
    ``[{'mode': 'bending 1', 'hz': ...}, ...]`` lowest first (``[]``: no elastic modes)."""
    return model_class(model).clamped_frequencies(cfg, n)


MODEL_NAMES = model_names()
