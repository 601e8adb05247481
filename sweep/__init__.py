"""masweep campaigns: TOML files expanded into scenes, run on dask, stored as netCDF."""
