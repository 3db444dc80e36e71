"""Executors that run campaign chunks: in process, a process pool, or Dask."""
