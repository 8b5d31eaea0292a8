"""mfv-jsb: prescribed-performance sliding-mode fault-tolerant control of a span-morphing UAV,
co-simulated on a JSBSim 6-DOF plant and on the paper's reduced longitudinal model.

The Python API (:mod:`mfv_jsb.api`), loaded on first use so that ``import mfv_jsb`` stays cheap:

- :func:`load_study` (path, plant=None) -> a validated study, ``.runs`` its run specs;
- :func:`fly` (spec, plant=None) -> :class:`Result`: ``status``, ``ok``, ``message``,
  ``metrics``, ``events``, ``table()`` (numpy arrays), ``to_dataframe()`` (with pandas);
- :func:`trim` (V, h, xi, gamma_deg, plant) -> a trim;
- :func:`linearize` (plant, V, h, xi, axes) -> a python-control ``StateSpace`` (optional extra
  ``mfv-jsb[control]``);
- :func:`completion` (folder) -> a results folder's completion record, or None.
"""

__version__ = "0.1.0"

_API = ("Result", "completion", "fly", "linearize", "load_study", "trim")
__all__ = ["__version__", *_API]


def __getattr__(name: str):
    """The API names, imported from :mod:`mfv_jsb.api` when first asked for."""
    if name in _API:
        from mfv_jsb import api
        return getattr(api, name)
    raise AttributeError(f"module 'mfv_jsb' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(list(globals()) + list(_API))
