"""The ``mfv-jsb`` command."""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys

from mfv_jsb.model import TrimError


def _trim(args: argparse.Namespace) -> int:
    from mfv_jsb.aero import load_aircraft
    from mfv_jsb.model import ReducedModel
    from mfv_jsb.plants import jsbsim

    gamma = math.radians(args.gamma_deg)
    if args.plant == "jsbsim":
        tr = jsbsim.trim(args.V, args.h, args.xi, gamma)
    else:
        tr = ReducedModel(load_aircraft()).trim(args.V, args.h, args.xi, gamma)
    print(json.dumps(tr.as_dict(), indent=2))
    return 0


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mfv-jsb", description=__doc__)
    p.add_argument("-v", "--verbose", action="store_true", help="show JSBSim's log messages")
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("trim", help="trim the vehicle and print alpha, theta, elevator, throttle as JSON")
    t.add_argument("--plant", choices=("reduced", "jsbsim"), default="reduced")
    t.add_argument("--V", type=float, default=50.0, help="airspeed, m/s (default 50)")
    t.add_argument("--h", type=float, default=3000.0, help="altitude above sea level, m (default 3000)")
    t.add_argument("--xi", type=float, default=0.0, help="span deformation in [0, 1] (default 0)")
    t.add_argument("--gamma-deg", type=float, default=0.0, help="flight-path angle, deg (default 0)")
    t.set_defaults(func=_trim)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (0 done, 2 bad input)."""
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return args.func(args)
    except (TrimError, ValueError) as exc:
        print(f"mfv-jsb {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
