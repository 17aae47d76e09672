"""The jobs: their outputs, the runner (resume, faults, Dask) and the smoke runs of every config."""
