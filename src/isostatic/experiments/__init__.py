"""The paper's protocols, composed from the library: pure, in memory, callable from a notebook.

Each module is one protocol (an angle-table row, the null-stress test, pull at an angle, contact
swaps, annealing, the ensemble-size study, the cluster pull, the speed-accuracy study, ...). An
experiment takes networks or ensembles (lists of :class:`isostatic.ContactNetwork`) and typed
settings, and returns frozen dataclasses or :class:`xarray.Dataset` objects. Nothing here reads or
writes files, logs, starts Dask or draws: :mod:`isostatic.workflow` does that around it.
"""
