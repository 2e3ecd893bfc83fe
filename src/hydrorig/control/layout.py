"""Index layout of controller parameter and state arrays (compile-time constants)."""

# swashplate controller parameters
(SW_KIND, SW_KPA, SW_KPB, SW_KIA, SW_KIB, SW_KDC2, SW_KDC1, SW_KDC0, SW_KP, SW_KI, SW_KD,
 SW_TF, SW_UMAX, SW_PMAX, SW_FFNOM, SW_PNOM) = range(16)
N_SW = 16
SW_SCHEDULED, SW_PID = 0, 1

# bypass (valve) controller parameters
BY_KIND, BY_KP, BY_KI, BY_KD, BY_TF, BY_UMAX = range(6)
N_BY = 6
BY_NONE, BY_PID, BY_RESETTABLE, BY_FLOW_PID = 0, 1, 2, 3

# controller state (both)
S_I, S_EPREV, S_D, S_INIT = range(4)
N_CS = 4
