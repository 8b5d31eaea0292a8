"""Build step: copy the aircraft, the shipped scenarios, their JSON Schemas and the example
controllers into the package as data.

[choice] The repository keeps ``aircraft/`` and ``scenarios/`` at the top (JSBSim's folder
convention: ``jsbsim --root . --aircraft mfv``; aerogen writes ``aircraft/``), so there is one
copy in the source tree. A wheel (``pip install .``) gets them copied to ``mfv_jsb/data/`` at
build time; ``MANIFEST.in`` puts them in the sdist, whose wheel is built the same way. An
editable install copies nothing and keeps reading the checkout (``mfv_jsb.vehicle.paths``).
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
#: (source folder under the checkout, file pattern): mirrored under mfv_jsb/data/.
#: docs/examples: the controller file example-own-controller.yaml and campaign-own-controller.yaml
#: name by path (../docs/examples/pitch_speed_pid.py), so every scenario `mfv-jsb list` shows flies.
DATA = (("aircraft/mfv", "*.xml"), ("scenarios", "*.yaml"), ("scenarios/schemas", "*.json"),
        ("docs/examples", "*.py"))


class BuildWithData(build_py):
    """build_py, then the aircraft and scenarios into ``<build_lib>/mfv_jsb/data/``."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return
        for folder, pattern in DATA:
            files = sorted((HERE / folder).glob(pattern))
            if not files:
                raise FileNotFoundError(f"no {pattern} under {HERE / folder}: not a full checkout or sdist")
            dest = Path(self.build_lib) / "mfv_jsb" / "data" / folder
            dest.mkdir(parents=True, exist_ok=True)
            for f in files:
                shutil.copy2(f, dest / f.name)


setup(cmdclass={"build_py": BuildWithData})
