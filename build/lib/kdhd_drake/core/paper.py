"""The paper's published numbers (Table 3 and the averaged claims of Section 5.2), for comparison."""

from .metrics import TABLE3_COLUMNS

# (comparison, law, t_ramp_s) -> the 13 values of TABLE3_COLUMNS, in Table 3 units.
TABLE3 = {
    ("I", "KD", 0.5): [25.48, 17.38, 34.74, 422.78, 8.6, 9.1, 12.8, 5.9, 6.3, 11.7, 0.2415, 0.2555, 0.2760],
    ("I", "KDHD", 0.5): [19.48, 15.43, 28.52, 470.35, 8.3, 8.8, 11.9, 5.4, 5.7, 9.9, 0.1980, 0.2100, 0.3925],
    ("II", "KD", 0.5): [31.36, 21.19, 42.29, 470.86, 7.6, 8.0, 11.2, 5.5, 5.7, 10.0, 0.2450, 0.2590, 0.2950],
    ("II", "KDHD", 0.5): [23.06, 18.25, 33.77, 557.19, 7.3, 7.7, 10.4, 4.2, 4.5, 7.2, 0.1700, 0.1800, 0.2960],
    ("III", "KD", 0.5): [37.36, 25.15, 49.89, 533.46, 6.8, 7.2, 10.1, 5.3, 5.5, 8.9, 0.2465, 0.2615, 0.3145],
    ("III", "KDHD", 0.5): [27.47, 21.67, 40.23, 640.80, 6.3, 6.7, 9.0, 3.1, 3.3, 5.3, 0.1425, 0.1520, 0.1520],
    ("I", "KD", 1.0): [12.35, 8.34, 16.28, 95.94, 4.1, 4.4, 6.1, 3.1, 3.3, 5.8, 0.2050, 0.2200, 0.2380],
    ("I", "KDHD", 1.0): [9.71, 7.72, 14.39, 122.15, 4.2, 4.4, 6.0, 2.9, 3.1, 5.2, 0.1640, 0.1755, 0.1825],
    ("II", "KD", 1.0): [15.26, 10.25, 20.12, 105.05, 3.6, 3.8, 5.5, 2.9, 3.0, 5.1, 0.1915, 0.2080, 0.2330],
    ("II", "KDHD", 1.0): [11.49, 9.12, 16.86, 140.73, 3.7, 3.9, 5.2, 2.2, 2.3, 3.8, 0.1365, 0.1475, 0.1515],
    ("III", "KD", 1.0): [18.18, 12.23, 23.99, 117.16, 3.2, 3.4, 4.9, 2.8, 2.9, 4.8, 0.1755, 0.1925, 0.2285],
    ("III", "KDHD", 1.0): [13.69, 10.84, 20.09, 160.68, 3.2, 3.4, 4.5, 1.6, 1.7, 2.8, 0.1110, 0.1205, 0.1270],
}

TABLE3_ROWS = [dict(zip(TABLE3_COLUMNS, v)) for v in TABLE3.values()]

# Section 5.2: average variation of KDHD with respect to KD over the six cases [%].
CLAIMS = {"IAE": -25.0, "max motor force": -17.6, "maximum error": -3.4, "settling time": -25.8,
          "total effort": +24.7}

METRIC_GROUPS = {
    "max motor force": ["tau1_max_N", "tau2_max_N", "tau3_max_N"],
    "total effort": ["E_tot_N2s"],
    "maximum error": ["emax_x_mm", "emax_y_mm", "emax_z_mm"],
    "IAE": ["iae_x_mm_s", "iae_y_mm_s", "iae_z_mm_s"],
    "settling time": ["ts_x_s", "ts_y_s", "ts_z_s"],
}
