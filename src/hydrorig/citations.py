"""The sources hydrorig implements, printed by ``hydrorig citations``."""

CITATIONS = [
    "The thesis: 'Energy-efficient hydraulic circuit' - a pump-controlled hydraulic motor with a DC-motor-driven "
    "swashplate and bypass flow control (model: Appendices B-D; parameters: Appendix C; tests: Chapters 3-5).",
    "Kavanagh, G.P. (1987). The dynamic modelling of an axial piston hydraulic pump (pump torque model, Appendix B.2).",
    "Merritt, H.E. (1967). Hydraulic Control Systems. Wiley (motor and valve models, Appendix D).",
    "Martin, D.J. (1992). Servo valve model (natural frequency 220 rad/s, damping 1.2, Appendix D.1).",
    "Ziegler, J.G. and Nichols, N.B. (1942). Optimum settings for automatic controllers. Trans. ASME 64 (Eqs 2.7-2.9).",
    "Karnopp, D. (1985). Computer simulation of stick-slip friction in mechanical dynamic systems. "
    "J. Dyn. Sys. Meas. Control 107 (stick-slip handling of the engine).",
]
