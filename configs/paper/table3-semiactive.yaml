# Maciejewski, Pecolt, Krzyzynski, Markiewicz (2017), Archives of Automotive Engineering 77(3) 85-95,
# doi:10.14669/AM.VOL77.ART6 -- Table 3, "Semi-active system" column: a seated human subject of
# 90 kg, semi-active sky-hook control (eqs. 6-7 with the plant's settings), band-limited white-noise
# base excitation 0.5-10 Hz at three intensities (measured; never simulated in the paper).
# Summary-level input of `seat-env diagnose` (spec diagnosis.md, "Summary-level data"):
#   seat-env diagnose configs/paper/table3-semiactive.yaml --plant paper --json out/diag-table3.json
source: "Maciejewski et al. 2017, Table 3, semi-active column"
rows:
  - {name: t3-1.02, load_kg: 90.0, controller: skyhook, rms_ms2: 1.02, tfe: 0.881, s_tx_mm: 21.1}
  - {name: t3-1.36, load_kg: 90.0, controller: skyhook, rms_ms2: 1.36, tfe: 0.857, s_tx_mm: 34.2}
  - {name: t3-1.91, load_kg: 90.0, controller: skyhook, rms_ms2: 1.91, tfe: 0.862, s_tx_mm: 39.4}
