"""Index layout of the compiled plant: states, plant parameters, recorded columns.

Plain integer constants so numba folds them at compile time.
"""

# --- states (the hose wall's stored volume, circuit/plant.py, is an extra state the engine keeps
#     internally: it starts in equilibrium with the pressure and is not part of y0)
TH, WP, CUR, PR, WM, THM, QV, QVD = range(8)
N_STATE = 8
STATE_NAMES = ("swash_angle_rad", "swash_speed_rad_s", "dc_current_A", "pump_pressure_Pa",
               "motor_speed_rad_s", "motor_angle_rad", "valve_spool_m3_s", "valve_spool_rate_m3_s2")

# --- flows returned by the right-hand side (m^3/s)
F_PUMP, F_MOTOR, F_BYPASS, F_LEAK, F_RELIEF = range(5)
N_FLOW = 5

# --- plant parameters (SI)
_P_NAMES = """
KQP CTP CM VOL BETA
JSW BSW TFC S1 S2 KP1 KP2 THMIN THMAX SWFIXED
KT KB RES IND AMPMODE KAMP KV IMAX VMAX VLIM TEMODEL TESCALE
HASMOTOR DM JM BM TFM TSM
RV2SET RV2K HASRV2
RV1SET RV1K TRSET TRK HASTR
HASVALVE KA KQ ZETA WN IRATED PRATED PMIN PFULL PLAM
HASNEEDLE PSUP CNMAX QSRCMAX HASFLOWSRC
FRICMODE FRICEPS
INVJSW INVJM NODEGAIN RV2RES INVSQRTPR PILOTINV
CW INVTAUW INVIND
""".split()
for _i, _n in enumerate(_P_NAMES):
    globals()["P_" + _n] = _i
N_PARAM = len(_P_NAMES)
PARAM_NAMES = tuple(_P_NAMES)

# --- recorded columns (one row per control sample)
RESULT_COLUMNS = ("t_s", "swash_deg", "swash_cmd_deg", "dc_current_A", "pump_pressure_Pa",
                  "motor_speed_rad_s", "speed_cmd_rad_s", "pump_flow_m3_s", "motor_flow_m3_s",
                  "bypass_flow_m3_s", "leak_flow_m3_s", "relief_flow_m3_s", "cavitation_flow_m3_s",
                  "valve_cmd")
EXTRA_COLUMNS = ("dc_cmd_V", "valve_spool_m3_s", "swash_rate_rad_s", "motor_angle_rad", "bypass_integrator_V",
                 "motor_speed_meas_rad_s")
(C_T, C_TH, C_THCMD, C_CUR, C_P, C_WM, C_WCMD, C_QP, C_QM, C_QV, C_QL, C_QR, C_QC, C_UV,
 C_UDC, C_SPOOL, C_WP, C_THM, C_IBY, C_WMEAS) = range(len(RESULT_COLUMNS) + len(EXTRA_COLUMNS))
N_COL = len(RESULT_COLUMNS) + len(EXTRA_COLUMNS)

# --- cumulative volumes (m^3)
V_PUMP, V_MOTOR, V_BYPASS, V_LEAK, V_RELIEF, V_CAV = range(6)
N_VOL = 6

# --- ripple sources (components/ripple.py): amplitudes, initial phasors, per-step rotations
_R_NAMES = """
ON A1_0 A1_1 A9_0 A9_1 M1_0 M1_1 M2_0 M2_1 M4_0 M4_1 COMM NBARS
P1C P1S P9C P9S ROT1C ROT1S ROT9C ROT9S PHM1C PHM1S PHM2C PHM2S PHM4C PHM4S PHCOMM
""".split()
for _i, _n in enumerate(_R_NAMES):
    globals()["R_" + _n] = _i
N_RIP = len(_R_NAMES)

# --- command extras: a sine added to the profile, and the bypass set-point in source mode
K_SINEAMP, K_SINEFREQ, K_SINET0, K_BYSET = range(4)
N_CMDX = 4
