# Maciejewski, Pecolt, Krzyzynski, Markiewicz (2017), Archives of Automotive Engineering 77(3) 85-95,
# doi:10.14669/AM.VOL77.ART6 -- Tables 2 and 3 (TFE_x and s_tx in mm) at the three intensities.
intensities_ms2: [1.02, 1.36, 1.91]
band_hz: [0.5, 10.0]
table2:   # 55 kg weights, semi-active sky-hook
  load_kg: 55.0
  simulation: {tfe: [1.050, 1.023, 0.997], s_tx_mm: [14.7, 22.1, 28.5]}
  measurement: {tfe: [1.018, 1.016, 1.012], s_tx_mm: [14.8, 21.5, 30.6]}
table3:   # 90 kg seated person, measured
  load_kg: 90.0
  passive: {tfe: [1.050, 1.046, 1.071], s_tx_mm: [18.2, 25.1, 28.2]}
  semiactive: {tfe: [0.881, 0.857, 0.862], s_tx_mm: [21.1, 34.2, 39.4]}
