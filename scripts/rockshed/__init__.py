"""Post-processing of the rock-shed DEM drop runs (docs/postprocessing.md).

Modules, one job each:
  errors       InputFileError, the one exception for unusable input
  readers      run-folder files (docs/run-outputs.md)
  signals      contact, peaks, derivatives, integrals of sampled signals
  energy       energy budget and its balance check
  analysis     the curves and scalars of one run
  summary      summary.json
  design       Labiouse et al. (1996) design formula
  experiments  CSV format of digitised experimental series
  plotting     common figure layout (Agg backend, captions)
  figures      figures of one run
  sweep        many run folders -> summary.csv, varied parameters
  table2       the seed's Table 2 (trend direction and size)
  sweep_plots  influence plots and peak force against drop height
  report       Markdown/HTML report
  compare      regression comparison with a reference summary
  cli          the rockshed-post command
  seed_study   the seed study's packing (spheres, solid fraction)
"""

__version__ = "0.1.0"
