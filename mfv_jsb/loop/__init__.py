"""How one run flows: the closed loop and the batched reduced-model runs."""
