#!/usr/bin/python3
"""Baseline of demogym's training benchmark: scikit-learn's MLPRegressor (lbfgs).

Reads inputs and targets written by `demogym bench` (a little-endian header of
three int64 N, n_in, n_out, then N*n_in and N*n_out float64, samples as rows),
scales both to [-1, 1] as MATLAB's mapminmax (the scaling demogym's net uses),
and trains a tanh net with the same hidden layer by L-BFGS in rounds of
warm-started iterations until the training MSE in the targets' units reaches
TARGET_MSE or MAX_ITER iterations have run. Prints one JSON object.
"""
import json
import sys
import time
import warnings

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.neural_network import MLPRegressor


def main() -> None:
    path, target_mse, hidden = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
    max_iter = int(sys.argv[4]) if len(sys.argv) > 4 else 20000
    with open(path, "rb") as f:
        n, n_in, n_out = np.frombuffer(f.read(24), dtype="<i8")
        x = np.frombuffer(f.read(8 * n * n_in), dtype="<f8").reshape(n, n_in)
        y = np.frombuffer(f.read(8 * n * n_out), dtype="<f8").reshape(n, n_out)
    lo, hi = x.min(0), x.max(0)
    xs = 2 * (x - lo) / np.where(hi > lo, hi - lo, 1) - 1
    ylo, yhi = y.min(0), y.max(0)
    yscale = np.where(yhi > ylo, (yhi - ylo) / 2, 1)
    ys = (y - ylo) / yscale - 1
    net = MLPRegressor(hidden_layer_sizes=(hidden,), activation="tanh", solver="lbfgs",
                       alpha=0.0, max_iter=100, warm_start=True, random_state=0, tol=0.0,
                       max_fun=10 ** 9)
    warnings.simplefilter("ignore", ConvergenceWarning)
    start = time.perf_counter()
    iterations, mse = 0, float("inf")
    while iterations < max_iter:
        net.fit(xs, ys.ravel() if n_out == 1 else ys)
        iterations += 100
        pred = net.predict(xs).reshape(n, n_out)
        mse = float(np.mean(((pred + 1) * yscale + ylo - y) ** 2))
        if mse <= target_mse:
            break
    seconds = time.perf_counter() - start
    print(json.dumps({"seconds": seconds, "mse": mse, "iterations": iterations,
                      "reached": mse <= target_mse, "sklearn_version": __import__("sklearn").__version__}))


if __name__ == "__main__":
    main()
