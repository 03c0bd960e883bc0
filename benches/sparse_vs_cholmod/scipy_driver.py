"""scipy's sparse direct solve on a Matrix Market file, timed, for
benches/sparse_vs_cholmod.sh only. scipy has no sparse Cholesky; it uses
SuperLU (splu) in symmetric mode (MMD on A + A^T, diagonal pivots), which
does analysis and factorization in one call (reported as factor_s).
usage: python3 scipy_driver.py A.mtx"""
import json
import sys
import time

import numpy as np
import scipy
import scipy.io
import scipy.sparse.linalg as sla

a = scipy.io.mmread(sys.argv[1]).tocsc()
b = a @ np.ones(a.shape[0])
t0 = time.perf_counter()
lu = sla.splu(a, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
              options={"SymmetricMode": True})
t1 = time.perf_counter()
x = lu.solve(b)
t2 = time.perf_counter()
r = np.linalg.norm(b - a @ x) / np.linalg.norm(b)
print(json.dumps({"n": a.shape[0], "nnz_l": int(lu.L.nnz), "ordering": "MMD_AT_PLUS_A (SuperLU)",
                  "analyze_s": 0.0, "factor_s": t1 - t0, "solve_s": t2 - t1,
                  "relative_residual": r, "scipy": scipy.__version__}))
