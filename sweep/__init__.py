"""masweep campaigns: TOML files expanded into scenes, run on dask, stored as netCDF.

For a notebook: `sweep.open_campaign(path)` (sweep.combine) reads a campaign.nc indexed for
selection by label or value, and `sweep.select(ds, axis=value, ...)` (sweep.selection)
picks points by label, quantity with units or SI number.
"""


def __getattr__(name):  # imported on first use: `import sweep.campaign` stays light
    if name == "open_campaign":
        from sweep.combine import open_campaign

        return open_campaign
    if name == "select":
        from sweep.selection import select

        return select
    raise AttributeError(f"module 'sweep' has no attribute {name!r}")
