# The paper's five experiment groups (model notes section 8), run by shark-reproduce
# as one batch. Every case also runs again with all six DOFs free to check that the
# attitude stays bounded. Angles in degrees and frequencies in Hz, as the names say.
integration:
  # RK4 step, s. The tail is the paper's kinematic one, a known function of time, taken at each
  # stage's own time (t, t + dt/2, t + dt), so the integration is fourth order in the step: at
  # 5 ms every metric lies within 1.5e-4 of the same run at 1 ms, but for the small roll maxima
  # of the symmetric 6-DOF cases (0.12 to 0.19 deg, within 2.4 %) and one time to 95 % a sample
  # apart (docs/benchmarks.md, ninth session).
  dt_s: 0.005
  sample_period_s: 0.02  # recording interval, 42 samples per period at 1.2 Hz
  duration_s: 60.0       # from rest; the slowest case (0.2 Hz) settles in about 35 s
  average_periods: 4     # metrics average the last 4 whole gait periods

surge:      # Fig. 8: surge speed over time from rest, offset 0
  frequencies_hz: [0.4, 0.6, 0.8, 1.0, 1.2]
speed:      # Fig. 9: mean cruise speed against frequency for five offsets
  frequencies_hz: [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2]
  offsets_deg: [0.0, 3.0, 6.0, 9.0, 12.0]
turning:    # Figs. 10 and 11: turning radius and yaw rate against offset
  frequencies_hz: [0.2, 0.6, 0.9, 1.2]
  offsets_deg: [2.0, 4.0, 6.0, 8.0, 10.0, 12.0]
  fit_from_s: 30.0  # circle fit to one point per period from here on (turn steady by then)
diving:     # Fig. 12: diving velocity against pectoral fin angle, offset 0
  frequencies_hz: [0.6, 0.8, 1.0, 1.2]
  fin_angles_deg: [0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0]
spiral:     # Figs. 13 and 14: spiral descent from rest
  frequency_hz: 0.5
  offset_deg: 10.0
  fin_angle_deg: 30.0
