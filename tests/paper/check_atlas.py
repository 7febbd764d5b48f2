"""Checks a `scripts/atlas --quick` output folder: every map opens with xarray, has the grid
the script asked for (4 x 3), no failed point, indicators in their ranges, and its figure."""
import os
import sys

import numpy as np
import xarray

folder = sys.argv[1]
for name in ["atlas_reduced_e_pitch", "atlas_reduced_e_length", "atlas_full_e_pitch"]:
    m = xarray.open_dataset(os.path.join(folder, name + ".h5"), group="map")
    assert m.megno.shape == (3, 4), (name, m.megno.shape)
    assert (m.status.values == 0).all(), (name, m.message.values)
    assert np.isfinite(m.megno.values).all() and (m.sali.values >= 0).all() and (m.sali.values <= np.sqrt(2) + 1e-12).all()
    assert ((m.slack_fraction.values >= 0) & (m.slack_fraction.values <= 1)).all()
    assert os.path.getsize(os.path.join(folder, "figures", name + ".png")) > 0
print("atlas outputs ok")
