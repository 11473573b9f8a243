"""Batch sweeps: sweep files, the process pool or Dask cluster, labelled datasets."""

__all__: list[str] = []
