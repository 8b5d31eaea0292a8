"""Controllers (SMC+PPC and the SMC, SMC-RL baselines), the PPC transformation and the guidance.

Every controller is ``control(params, tr: Tracking, sub: Subsystems) -> Command``;
``CONTROLLERS[name] = (control, presets)`` for the package's three paper controllers (the
stateful ``smc_ppc_ftc`` is reached through the registry); ``preset(name, preset_name)``
returns a frozen parameter set of any controller (:mod:`mfv_jsb.control.registry`: registered
names and ``module:Class`` paths), which carries its paired altitude guidance in ``.guidance``.
The loop flies controllers through their declarations (:mod:`mfv_jsb.control.interface`).
"""

from __future__ import annotations

from typing import Any, Callable

from mfv_jsb.control import smc, smc_ppc, smc_rl
from mfv_jsb.control.common import Command, Subsystems, Tracking

ControlFunction = Callable[[Any, Tracking, Subsystems], Command]

CONTROLLERS: dict[str, tuple[ControlFunction, dict[str, Any]]] = {
    "smc_ppc": (smc_ppc.control, smc_ppc.PRESETS),
    "smc": (smc.control, smc.PRESETS),
    "smc_rl": (smc_rl.control, smc_rl.PRESETS),
}


def preset(controller_name: str, preset_name: str) -> Any:
    """Parameter preset ``preset_name`` of controller ``controller_name``.

    Raises
    ------
    KeyError
        With a message listing the valid names, if either name is unknown.
    """
    from mfv_jsb.control.registry import resolve

    presets = resolve(controller_name).presets
    try:
        return presets[preset_name]
    except KeyError:
        raise KeyError(
            f"unknown preset {preset_name!r} for controller {controller_name!r}; "
            f"valid: {', '.join(sorted(presets))}"
        ) from None


__all__ = ["CONTROLLERS", "Command", "Subsystems", "Tracking", "preset"]
