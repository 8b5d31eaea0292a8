"""Unit conversions, with JSBSim's own constants (src/FGJSBBase.h) so both plants agree exactly."""

import math

FT_TO_M = 0.3048                 # JSBSim fttom
KG_TO_SLUG = 0.06852168          # JSBSim kgtoslug
SLUG_TO_LB = 32.174049           # JSBSim slugtolb (weight of one slug, lbf)
LBF_PER_N = KG_TO_SLUG / FT_TO_M
KGM2_TO_SLUGFT2 = KG_TO_SLUG / FT_TO_M**2
M2_TO_FT2 = 1.0 / FT_TO_M**2
KGM3_TO_SLUGFT3 = KG_TO_SLUG * FT_TO_M**3
RAD_TO_DEG = 180.0 / math.pi
DEG_TO_RAD = math.pi / 180.0
