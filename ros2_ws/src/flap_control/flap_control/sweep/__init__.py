"""Parameter sweeps and Monte Carlo studies over the embedded runner (`flap sweep`).

spec.py (what to vary, seeds), executors.py (local pool, Dask, Ray), runfn.py (one run: scenario ->
runner -> metrics -> row), results.py (Parquet/CSV, resume), plots.py (figures, summary), cli.py,
bench.py. Kept free of heavy imports: worker processes import this package first.
"""
