"""The seed study's packing (a 3D DEM study of the EPFL drop tests,
Electronic Journal of Geotechnical Engineering, 2006: Table 1 and its text),
which the bed and the rolling study are compared with (drivers/bedcache.py,
rolling.py)."""

SEED_SPHERES = 5592          # spheres in the 3.4 x 3.4 x 0.5 m bed
SEED_SOLID_FRACTION = 0.53   # about; in the 0.5 m bed
