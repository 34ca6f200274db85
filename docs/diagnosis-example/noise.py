# a stand's sensors: accelerometer noise 0.05 m/s^2 RMS plus a 0.02 m/s^2 offset, LVDT noise 0.1 mm RMS
import sys, numpy as np
from seat_env.runs import read_runs, write_run
rng = np.random.default_rng(0)
for folder in sys.argv[1:]:
    for run in read_runs(folder):
        run.a_seat = run.a_seat + rng.normal(0, 0.05, run.a_seat.size) + 0.02
        run.x_rel = run.x_rel + rng.normal(0, 1e-4, run.x_rel.size)
        run.extra = {}
        write_run(run, folder, overwrite=True)
