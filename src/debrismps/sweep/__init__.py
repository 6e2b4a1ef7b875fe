"""Ensembles of a case on Dask: ``debrismps sweep`` (docs/sweeps.md).

``spec`` reads and checks sweep files, ``design`` expands them into members named by the hash
of their case, ``execute`` runs each member as its own ``debrismps run`` process on a Dask
cluster, ``results`` and ``figures`` turn the member runs into the sweep's table and figures,
and ``runner`` ties them together.
"""
