"""`make bench`: every benchmark, then one JSON line with the headline figures."""

import json

from benchmarks import engine_throughput


def main() -> None:
    results = {"engine": engine_throughput.run()}
    summary = {
        "particle_impacts_per_second": results["engine"]["particle_impacts_per_second"],
        "ratio_to_kernel": results["engine"]["ratio_to_kernel"],
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
