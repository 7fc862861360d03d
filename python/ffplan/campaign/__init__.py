"""Campaigns on Dask: Monte Carlo dispersions of a plan and reachability atlases over design parameters.

``monte_carlo(params, plan, n, dispersion, seed=0, client=None)``: the plan's feed-forward torques simulated
(``ffplan.simulate``) on n systems drawn from ``dispersion``; returns a MonteCarloResult (``.table``, a pandas
DataFrame with one row per run; ``.summary``; Parquet/CSV and PNG writers).
``atlas(params, theta_in, theta1_fin, theta2_fin, x, y)``: ``ffplan.reachable_attitudes`` over a grid of two
design parameters (e.g. m0/(m1+m2) and l1/l2); returns an AtlasResult (table and heat map).

Both run in this process for tiny campaigns and otherwise on a ``distributed.LocalCluster`` sized to the machine,
or on any Dask cluster (``client=`` a Client or a scheduler address); results are bit-identical whatever the
number of workers, survive a lost worker, and resume from an output folder (``out=``). See ``engine``.
All physics is the C++ core's; this package samples, schedules and tabulates. Needs pandas (and dask[distributed]
for clusters; pyarrow for Parquet, matplotlib for the figures): ``pip install 'ffplan[campaign]'``.
"""
from .atlas import AtlasResult, atlas
from .dispersion import ANGLE_KEYS, KEYS, PARAM_KEYS
from .montecarlo import MonteCarloResult, monte_carlo

__all__ = ["monte_carlo", "MonteCarloResult", "atlas", "AtlasResult", "KEYS", "PARAM_KEYS", "ANGLE_KEYS"]
