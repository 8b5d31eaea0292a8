"""Realism effects between controller and plant: actuators, engine, sensors, turbulence, mass.

``config`` holds the ``realism:`` settings and the two profiles; ``actuator``, ``sensor`` and
``turbulence`` hold the per-step kernels and the seeded series both plants share; ``plant``
maps a run's settings onto each plant (JSBSim properties, reduced-plant blocks, wind series).
See docs/realism.md.
"""
