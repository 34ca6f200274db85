# table3-semiactive.yaml split for `seat-env diagnose`: the 1.36 m/s^2 row (held out).
#   seat-env diagnose configs/paper/splits/table3-semiactive-fit.yaml --holdout configs/paper/splits/table3-semiactive-holdout.yaml
source: "Maciejewski et al. 2017, Table 3, semi-active column"
rows:
  - {name: t3-1.36, load_kg: 90.0, controller: skyhook, rms_ms2: 1.36, tfe: 0.857, s_tx_mm: 34.2}
