"""The sweeps scale out on dask.distributed, through the executor the sweep functions accept
(``Client.get_executor()``), with the same numbers as the local process pool."""

from __future__ import annotations

import numpy as np
import pytest

from grasplib.sweep import sweep_length

distributed = pytest.importorskip("distributed")

GRID = {"phi1": (25.0, 45.0), "phi2": (0.0, 45.0), "k_ratio": (0.1,), "r": (0.5, 0.9)}


def test_sweep_on_a_dask_local_cluster_equals_the_process_pool():
    local = sweep_length(**GRID, jobs=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        executor = client.get_executor()
        remote = sweep_length(**GRID, executor=executor, progress=False)
    assert remote.meta["timing"]["executor"] == type(executor).__name__
    for key in ("outcome", "x_c_max", "mean_force", "max_force"):
        np.testing.assert_array_equal(remote.data[key], local.data[key], err_msg=key)
