"""The paper's published numbers (Tables 3-6), with two misprints corrected (``PRINTED``).

Keys are the ones used by the fit, the report and tables.json. Complex eigenvalues are listed
by their upper-half-plane member. Table 3's pitch-rate gain is printed -3.144; it is -0.3144:
with -3.144 no plant makes the printed gains optimal, with -0.3144 the implied plant has the
Table 1 static margin. Table 5's flaperon-only u0 gain is printed -3.84e-1; it is -3.84e-2:
an exponent misprint (every other u0 gain of Table 5 is of order 1e-2). docs/paper.md gives
the arithmetic.
"""

from __future__ import annotations

#: Design velocity (ft/s) and control weight of every design in the paper.
DESIGN_VELOCITY = 1000.0
RHO = 25.0
#: Table 2 labels of the root loci.
VELOCITY_LABELS = {"L": 500.0, "D": 1000.0, "O": 1400.0, "H": 2000.0}
#: Table 6 stick excitation: stationary variance of the commanded pitch rate, (rad/s)^2.
STICK_VARIANCE = 0.061
#: The sharp vertical gust of Figs. 4, 5, 12 and 13, ft/s (positive up).
SHARP_GUST_FT_S = 8.73

STATES = ("u0", "alpha", "theta", "q")
FLEX_STATES = (*STATES, "Z_T", "Z_T_dot")

#: Values as printed, where the tables below hold a corrected value.
PRINTED = {"table3.gains.q": -3.144, "table5.flaperon.gains.flaperon.u0": -3.84e-1}

#: Table 4 entries printed with one significant digit: 0.002 stands for 0.0015-0.0025.
ONE_DIGIT = frozenset({
    "table4.rigid.eigenvectors.slow.u0", "table4.flexible.eigenvectors.slow.u0",
    "table4.flexible.eigenvectors.bending.alpha", "table4.flexible.eigenvectors.bending.theta",
    "table4.flexible.eigenvectors.bending.q",
})

TABLE3 = {
    "gains": {"u0": 7.00e-3, "alpha": -1.908, "theta": -9.011e-3, "q": -0.3144,
              "theta_c": 8.123e-2},
    "eigenvalues": [complex(-17.23), complex(-4.78), complex(-0.008, 0.044)],
}

TABLE4 = {
    "rigid": {
        "eigenvalues": [complex(-17.23), complex(-4.78)],
        "eigenvectors": [
            {"u0": 7.64e-4, "alpha": 0.076, "theta": 0.058, "q": 0.995},
            {"u0": 0.002, "alpha": 0.369, "theta": 0.190, "q": 0.910},
        ],
    },
    "flexible": {
        "eigenvalues": [complex(-13.56), complex(-8.24), complex(-10.87, 57.94)],
        "eigenvectors": [
            {"u0": 8.49e-4, "alpha": 0.093, "theta": 0.066, "q": 0.892, "Z_T": 0.032,
             "Z_T_dot": 0.436},
            {"u0": 0.001, "alpha": 0.169, "theta": 0.103, "q": 0.850, "Z_T": 0.059,
             "Z_T_dot": 0.484},
            {"u0": 2.00e-5, "alpha": 0.002, "theta": 0.001, "q": 0.080, "Z_T": 0.017,
             "Z_T_dot": 0.996},
        ],
    },
}

#: Table 5: flexible-aircraft designs. Gains per surface; 'both' lists canard then flaperon
#: as printed ("canard/flaperon").
TABLE5 = {
    "canard": {
        "eigenvalues": [complex(-9.88, 59.1), complex(-17.84), complex(-5.26)],
        "gains": {"canard": {"u0": 1.77e-2, "alpha": -1.98, "theta": -9.56e-3, "q": -0.32,
                             "Z_T": 1.95e-4, "Z_T_dot": -1.17e-6, "theta_c": 8.17e-2}},
    },
    "flaperon": {
        "eigenvalues": [complex(-9.89, 59.1), complex(-12.44), complex(-7.24)],
        "gains": {"flaperon": {"u0": -3.84e-2, "alpha": 5.21, "theta": 9.52e-3, "q": 0.67,
                               "Z_T": -3.63e-4, "Z_T_dot": -2.54e-6, "theta_c": -3.81e-2}},
    },
    "both": {
        "eigenvalues": [complex(-9.89, 59.1), complex(-18.13), complex(-5.32)],
        "gains": {
            "canard": {"u0": 1.52e-2, "alpha": -1.70, "theta": -9.34e-3, "q": -0.28,
                       "Z_T": 1.77e-4, "Z_T_dot": 1.07e-6, "theta_c": 8.50e-2},
            "flaperon": {"u0": -6.17e-3, "alpha": 0.692, "theta": 1.72e-3, "q": 0.11,
                         "Z_T": -6.23e-5, "Z_T_dot": -3.35e-7, "theta_c": -2.16e-2},
        },
    },
}

#: Table 6: RMS surface activity, rad, as [flaperon, canard] (None where unused).
TABLE6 = {"canard": [None, 0.0180], "flaperon": [0.0092, None], "both": [0.0077, 0.0173]}

#: Cost weights (gamma on the flaperon, beta on the canard) of each Table 5 design.
DESIGN_WEIGHTS = {"canard": (0.0, 1.0), "flaperon": (1.0, 0.0), "both": (1.0, 1.0)}
