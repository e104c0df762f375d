"""Parameter sweeps and Monte Carlo studies over the embedded runner (`flap sweep`).

spec.py (what to vary, per-run seeds), executors.py (local pool, serial, Dask, Ray), runfn.py (one
run: scenario -> runner -> bag -> analyze_bag -> row), robot_model.py (per-run robot changes),
driver.py (missing runs -> executor -> rows as they finish), results.py (journal + Parquet/CSV,
resume), plots.py (figures, summary), cli.py (`flap sweep`), bench.py (`flap bench sweep`).
Kept free of heavy imports: worker processes import this package first.
"""
