# Linear spring + viscous damper: the classical baseline, checked against closed forms.
# An example set near the hydro-pneumatic unit's small-amplitude behaviour (about 0.5 Hz).
type: linear
stiffness_n_per_m: 26000.0
damping_n_s_per_m: 8000.0
