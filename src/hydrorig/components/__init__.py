"""Component models, one module per part of the circuit, each a set of plain
compiled functions citing the thesis equation it implements (SI units).

dc_motor, swashplate, pump, node, hydraulic_motor, relief_valve, servo_valve
"""
