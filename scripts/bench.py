"""``make bench``: every benchmark of the project, each against its named baseline in
the same run. Results are also written to ``out/bench.json``."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from leg_sim.fileio import write_json  # noqa: E402

BENCHES = ("bench_walking", "bench_running", "bench_anchor")


def _load(name):
    spec = importlib.util.spec_from_file_location(name, HERE / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main() -> int:
    results = {}
    for name in BENCHES:
        if not (HERE / f"{name}.py").exists():
            continue
        print(f"== {name}", flush=True)
        results[name] = _load(name).main()
        print(flush=True)
    write_json(Path("out") / "bench.json", results)
    print("results in out/bench.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
