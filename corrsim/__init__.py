"""corrsim: prediction of rail corrugation growth on curves.

Layers: ``contact`` and ``wear`` hold the physics kernels (numpy/scipy/numba only), ``models`` the Exudyn
vehicle-track models, ``corrsim`` the study configuration, orchestration, benchmarks and reports, and
``cli`` the command line.
"""

__version__ = "0.1.0"
