# Maciejewski, Pecolt, Krzyzynski, Markiewicz (2017), Archives of Automotive Engineering 77(3) 85-95,
# doi:10.14669/AM.VOL77.ART6 -- Table 2, "Measurement" column: the seat loaded with 55 kg weights
# (a rigid mass), semi-active sky-hook control (eqs. 6-7 with the plant's settings), band-limited
# white-noise base excitation 0.5-10 Hz at three intensities.
# Summary-level input of `seat-env diagnose` (spec diagnosis.md, "Summary-level data"):
#   seat-env diagnose configs/paper/table2-measured.yaml --plant paper --json out/diag-table2.json
source: "Maciejewski et al. 2017, Table 2, measurement column"
rows:
  - {name: t2-1.02, load_kg: 55.0, controller: skyhook, rms_ms2: 1.02, tfe: 1.018, s_tx_mm: 14.8}
  - {name: t2-1.36, load_kg: 55.0, controller: skyhook, rms_ms2: 1.36, tfe: 1.016, s_tx_mm: 21.5}
  - {name: t2-1.91, load_kg: 55.0, controller: skyhook, rms_ms2: 1.91, tfe: 1.012, s_tx_mm: 30.6}
