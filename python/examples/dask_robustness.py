"""The robustness study's Monte-Carlo samples on a Dask cluster, written as the same
robustness.csv that `flexjoint robustness` writes with the same flags.

    python dask_robustness.py --robot scara2 --out robustness.csv -- --quick --samples 20 --seed 3

`flexjoint.robustness_sample(robot, flags, i)` is a pure function of its arguments (each
sample draws from its own random stream), so any engine that maps a function over a list can
run it: here a LocalCluster of worker processes; for a real cluster replace the LocalCluster
line by `Client("tcp://scheduler:8786")`. On Ray the same map is
`ray.get([ray.remote(flexjoint.robustness_sample).remote(robot, flags, i) for i in indices])`.
Each worker designs the nominal controllers once and keeps them for its later samples.
"""

import argparse
import sys

import flexjoint
from dask.distributed import Client, LocalCluster


def samples_of(flags):
    """The sample count the flags ask for (as `flexjoint robustness` reads it)."""
    if "--samples" in flags:
        return int(flags[flags.index("--samples") + 1])
    return 4 if "--quick" in flags else 200


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="scara2")
    parser.add_argument("--out", default="robustness.csv")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("flags", nargs="*", help="the flags of `flexjoint robustness`, after --")
    a = parser.parse_args(argv)
    indices = list(range(samples_of(a.flags) + 1))  # sample 0 is the nominal plant
    with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True) as cluster, Client(cluster) as client:
        futures = client.map(flexjoint.robustness_sample, [a.robot] * len(indices), [a.flags] * len(indices), indices)
        parts = client.gather(futures)
    with open(a.out, "w", newline="") as f:
        f.write(flexjoint.robustness_csv(parts))
    print(f"wrote {a.out} ({len(indices)} samples on {a.workers} workers)", file=sys.stderr)


if __name__ == "__main__":
    main()
