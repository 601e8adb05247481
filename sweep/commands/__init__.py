"""One module per group of CLI commands; importing a module registers its commands on `sweep.app.app`."""
