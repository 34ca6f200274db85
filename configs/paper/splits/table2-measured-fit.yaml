# table2-measured.yaml split for `seat-env diagnose`: the 1.02 and 1.91 m/s^2 rows (fitted).
#   seat-env diagnose configs/paper/splits/table2-measured-fit.yaml --holdout configs/paper/splits/table2-measured-holdout.yaml
source: "Maciejewski et al. 2017, Table 2, measurement column"
rows:
  - {name: t2-1.02, load_kg: 55.0, controller: skyhook, rms_ms2: 1.02, tfe: 1.018, s_tx_mm: 14.8}
  - {name: t2-1.91, load_kg: 55.0, controller: skyhook, rms_ms2: 1.91, tfe: 1.012, s_tx_mm: 30.6}
