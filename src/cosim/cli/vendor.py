"""``cosim swap`` and ``cosim check-fmu``: a vendor's FMU in one of our archives (see :mod:`cosim.thirdparty`)."""
from __future__ import annotations

from pathlib import Path

from ..model import system


def add_parsers(sub) -> None:
    components = ", ".join(system.COMPONENTS)
    p = sub.add_parser("swap", help="replace one component of an .ssp by a vendor's FMU",
                       description="Write a copy of ARCHIVE in which COMPONENT is FMU: the FMU's interface is "
                       "checked against the component's signal table (docs/signals.md), the SSD rewired, every "
                       "parameter set carried under its name with its values mapped by name. "
                       f"Components: {components}.")
    p.add_argument("archive", help="one of our .ssp archives")
    p.add_argument("component", help=f"the component to replace ({components})")
    p.add_argument("fmu", help="the vendor's FMU")
    p.add_argument("--out", required=True, help="the new .ssp")
    p.set_defaults(func=cmd_swap)

    p = sub.add_parser("check-fmu", help="check a vendor's FMU against the contract (docs/vendor-contract.md)",
                       description="The vendor contract as a command: fmpy's validation, the interface match, the "
                       "outputs at t = 0, the answer to a NaN input and to a bad parameter, a short closed loop "
                       "with the rest of the system in our runner and in libcosim, and their agreement. Prints a "
                       "checklist; exit status 1 when an item fails.")
    p.add_argument("fmu", help="the vendor's FMU")
    p.add_argument("--as", dest="component", required=True, help=f"the component it replaces ({components})")
    p.add_argument("--ssp", default="build/ssp/s1_virtual.ssp",
                   help="the archive of the closed loop and of the parameter set (default: build/ssp/s1_virtual.ssp)")
    p.add_argument("--stop-time", type=float, default=2.0, help="length of the closed loop, s (default 2)")
    p.add_argument("--tol", type=float, default=1e-9, help="agreement required between the masters (default 1e-9)")
    p.add_argument("--no-libcosim", dest="libcosim", action="store_false", help="skip the libcosim run")
    p.set_defaults(func=cmd_check_fmu)


def cmd_swap(args) -> int:
    from ..thirdparty.vendor_swap import swap

    report = swap(args.archive, args.component, args.fmu, args.out)
    for line in report.lines():
        print(line)
    return 0


def cmd_check_fmu(args) -> int:
    from ..thirdparty.check_fmu_process import check_fmu_isolated  # a crashing FMU ends a child process only

    items = check_fmu_isolated(args.fmu, args.component, ssp=Path(args.ssp), stop_time=args.stop_time, tol=args.tol,
                               libcosim=args.libcosim, echo=lambda line: print(line, flush=True))
    return 0 if all(i.ok for i in items) else 1
