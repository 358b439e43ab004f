"""``python -m finger_lq plot DIR [--gif]`` draws a run's figures; ``python -m finger_lq study ...`` runs a
study (the same as the ``finger_lq-study`` command). ``finger_lq --plot`` calls the first."""
import sys


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    commands = {"plot": "finger_lq.plot", "study": "finger_lq.studies"}
    if not argv or argv[0] not in commands:
        print("usage: python -m finger_lq {plot DIR [--gif] | study {switching-time,surface-uncertainty} ...}",
              file=sys.stderr)
        return 2
    if argv[0] == "plot":
        from .plot import main as command
    else:
        from .studies import main as command
    return command(argv[1:])


if __name__ == "__main__":
    raise SystemExit(main())
