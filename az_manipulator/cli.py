"""The ``az-manipulator`` command line. Subcommands load their modules lazily."""
from __future__ import annotations

import importlib
import sys

COMMANDS = {
    "doctor": ("az_manipulator.doctor", "report Python, packages and the render device"),
    "demo": ("az_manipulator.demo", "run one scripted episode and print what happened"),
    "eval": ("az_manipulator.evaluation.cli", "evaluate a policy over levels of the tasks"),
    "record": ("az_manipulator.sim.recording", "record observation fixtures from episodes"),
    "report": ("az_manipulator.reporting.report", "build an HTML report from evaluation folder(s)"),
    "render": ("az_manipulator.reporting.figures", "render figures from fixtures or a live episode"),
}


def usage() -> str:
    lines = ["usage: az-manipulator COMMAND [options]", "", "commands:"]
    lines += [f"  {name:<8} {help_}" for name, (_, help_) in COMMANDS.items()]
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(usage())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"az-manipulator: unknown command {name!r}; choose from {', '.join(COMMANDS)}", file=sys.stderr)
        return 2
    module = COMMANDS[name][0]
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as err:
        if err.name and module.startswith(err.name):
            print(f"az-manipulator: command {name!r} is not available in this version", file=sys.stderr)
            return 2
        raise
    return int(mod.main(rest) or 0)


if __name__ == "__main__":
    sys.exit(main())
