"""Output: ParaView particle series, CSV time series, JSON summaries."""
