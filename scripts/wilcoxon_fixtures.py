#!/usr/bin/env python3
"""Reference p-values of the Wilcoxon signed-rank test from scipy, for ivf-sim's test of
`stats::wilcoxon_p` (crates/sim/tests/wilcoxon.rs).

    scripts/.venv/bin/python scripts/wilcoxon_fixtures.py > crates/results/tests/fixtures/wilcoxon.json

Cases: samples of 1 to 80 differences, some with ties (rounded values) and zeros, from a fixed
numpy seed. With at most 50 non-zero differences the reference is scipy's exact test
(`zero_method="wilcox", method="exact"`), above it the normal approximation without continuity
correction (`method="asymptotic", correction=False`): the rule `wilcoxon_p` follows.
"""
import json
import sys
import warnings

import numpy as np
import scipy
from scipy import stats


def main():
    rng = np.random.default_rng(20261220)
    cases = []
    for n in [1, 2, 3, 4, 5, 6, 8, 10, 12, 13, 15, 20, 25, 30, 40, 49, 50, 51, 55, 60, 80]:
        for kind in ["continuous", "ties", "zeros", "shifted"]:
            d = rng.normal(0.0, 1.0, n)
            if kind == "ties":
                d = np.round(d * 2) / 2
            elif kind == "zeros":
                d = np.round(d * 2) / 2
                d[: max(1, n // 5)] = 0.0
            elif kind == "shifted":
                d = d + 0.8
            nonzero = int(np.count_nonzero(d))
            if nonzero == 0:
                continue
            method = "exact" if nonzero <= 50 else "asymptotic"
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                p = stats.wilcoxon(d, zero_method="wilcox", correction=False, method=method).pvalue
            cases.append({"d": [float(x) for x in d], "method": method, "p": float(p)})
    json.dump({"scipy": scipy.__version__, "cases": cases}, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
