# table2-measured.yaml split for `seat-env diagnose`: the 1.36 m/s^2 row (held out).
#   seat-env diagnose configs/paper/splits/table2-measured-fit.yaml --holdout configs/paper/splits/table2-measured-holdout.yaml
source: "Maciejewski et al. 2017, Table 2, measurement column"
rows:
  - {name: t2-1.36, load_kg: 55.0, controller: skyhook, rms_ms2: 1.36, tfe: 1.016, s_tx_mm: 21.5}
