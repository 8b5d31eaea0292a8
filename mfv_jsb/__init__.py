"""mfv-jsb: prescribed-performance sliding-mode fault-tolerant control of a span-morphing UAV,
co-simulated on a JSBSim 6-DOF plant and on the paper's reduced longitudinal model."""

__version__ = "0.1.0"
