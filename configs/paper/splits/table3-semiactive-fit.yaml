# table3-semiactive.yaml split for `seat-env diagnose`: the 1.02 and 1.91 m/s^2 rows (fitted).
#   seat-env diagnose configs/paper/splits/table3-semiactive-fit.yaml --holdout configs/paper/splits/table3-semiactive-holdout.yaml
source: "Maciejewski et al. 2017, Table 3, semi-active column"
rows:
  - {name: t3-1.02, load_kg: 90.0, controller: skyhook, rms_ms2: 1.02, tfe: 0.881, s_tx_mm: 21.1}
  - {name: t3-1.91, load_kg: 90.0, controller: skyhook, rms_ms2: 1.91, tfe: 0.862, s_tx_mm: 39.4}
