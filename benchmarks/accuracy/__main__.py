"""`python -m benchmarks.accuracy`: run the study and write its report, or
`--export` the study scenes and their references (see the package docstring)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from benchmarks import accuracy
from benchmarks.accuracy.report import DOCS, error_images, plot, write_csv, write_report
from benchmarks.accuracy.study import (
    FULL_REPEATS, FULL_SIZE, KNOBS, QUICK_REPEATS, QUICK_SIZE, SCENES, Study, export, run_study, thread_check,
)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.accuracy", description=accuracy.__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help=f"{QUICK_SIZE[0]}x{QUICK_SIZE[1]}, fewer levels, "
                                                         f"{QUICK_REPEATS} runs (a smoke run, under two minutes)")
    ap.add_argument("--docs", type=Path, default=DOCS, help="where accuracy.md, accuracy.csv and img/ go")
    ap.add_argument("--scenes", nargs="+", choices=list(SCENES), help="only these scenes")
    ap.add_argument("--knobs", nargs="+", choices=list(KNOBS), help="only these knobs")
    ap.add_argument("--threads", type=int, default=1,
                    help="Numba threads (default 1: on a shared machine, parallel regions wait for busy cores)")
    ap.add_argument("--export", type=Path, metavar="DIR",
                    help="write the study scenes (TOML) and their references (.npy) to DIR, and exit")
    args = ap.parse_args(argv)
    import numba

    numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    if args.export:
        export(args.export, args.quick)
        return
    t0 = time.perf_counter()
    size = QUICK_SIZE if args.quick else FULL_SIZE
    threads = thread_check(size, QUICK_REPEATS if args.quick else FULL_REPEATS)
    print(f"render ms by Numba threads: {threads}", flush=True)
    study = Study()
    run_study(args.scenes, args.knobs, quick=args.quick, keep_images=True,
              progress=lambda m: print(m, flush=True), study=study)
    rows = study.rows
    docs = args.docs
    img_dir = docs / "img"
    img_dir.mkdir(parents=True, exist_ok=True)
    write_csv(rows, docs / "accuracy.csv")
    images = error_images(study, img_dir)
    try:
        plots = plot(rows, img_dir, study.settings)
    except ImportError:
        print("matplotlib is missing (pip install matplotlib, or '.[bench]'): no plots", flush=True)
        plots = []
    elapsed = time.perf_counter() - t0
    command = "python -m benchmarks.accuracy" + (" --quick" if args.quick else "") + \
        (f" --threads {args.threads}" if args.threads != 1 else "")
    write_report(docs / "accuracy.md", rows, study, command, elapsed, plots, images, threads)
    print(f"wrote {docs / 'accuracy.md'}, {docs / 'accuracy.csv'} and {len(plots) + len(images)} images "
          f"in {elapsed:.0f} s", flush=True)


if __name__ == "__main__":
    main()
