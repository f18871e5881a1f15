"""A worker process for isolated FMUs: ``python -m sphere_cosim._worker [--region FD] [--spin B:Y]``,
started by the engine itself; it serves one FMU instance to its master over its standard streams."""
import argparse
import sys

from . import _native


def main() -> int:
    parser = argparse.ArgumentParser(prog="sphere_cosim._worker")
    parser.add_argument("--region", type=int)
    parser.add_argument("--spin")
    args = parser.parse_args()
    try:
        _native.serve_worker(args.region, args.spin)
    except _native.CosimError as e:
        print(f"cosim worker: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
