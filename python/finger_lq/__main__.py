"""``python -m finger_lq plot DIR [--gif]`` draws a run's figures; ``python -m finger_lq study ...`` runs a
study (the same as the ``finger_lq-study`` command); ``python -m finger_lq docs`` says where the built
documentation is. ``finger_lq --plot`` calls the first."""
import sys
from pathlib import Path

USAGE = "usage: python -m finger_lq {plot DIR [--gif] | study {switching-time,surface-uncertainty} ... | docs}"


def docs(argv) -> int:
    """Prints the built pages' index (docs/_build/html/index.html of the clone this is run in, found from the
    working directory up), or how to build them. They are built in a clone, not shipped in the wheel."""
    if argv:
        print("usage: python -m finger_lq docs", file=sys.stderr)
        return 2
    here = Path.cwd().resolve()
    for folder in (here, *here.parents):
        index = folder / "docs" / "_build" / "html" / "index.html"
        if index.is_file():
            print(index)
            return 0
        if (folder / "docs" / "conf.py").is_file():
            print(f"not built yet: run `bash scripts/docs.sh` in {folder} (the pages go to {index})", file=sys.stderr)
            return 1
    print("the documentation is built in a clone of finger_lq: `bash scripts/docs.sh` writes "
          "docs/_build/html/index.html (run this command inside the clone to get its path)", file=sys.stderr)
    return 1


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    commands = {"plot": "finger_lq.plot", "study": "finger_lq.studies", "docs": None}
    if not argv or argv[0] not in commands:
        print(USAGE, file=sys.stderr)
        return 2
    if argv[0] == "docs":
        return docs(argv[1:])
    if argv[0] == "plot":
        from .plot import main as command
    else:
        from .studies import main as command
    return command(argv[1:])


if __name__ == "__main__":
    raise SystemExit(main())
