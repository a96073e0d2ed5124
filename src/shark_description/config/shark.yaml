# Parameter set of the three-joint robotic shark.
#
# Every entry is {value, unit, source}. "paper" is the 2022 journal paper the model
# comes from (figures as restated in the project's model notes, sections 1-9);
# "chosen" marks a value the paper does not give, with the reasoning; "calibrated"
# marks the single calibrated value (see shark-calibrate). Frames: body FRD with the
# origin at the CG (movable weight centred), Fossen signs for hydrodynamic
# derivatives. The loader converts to SI and checks unit and range.

rigid_body:
  mass: {value: 8.2, unit: kg, source: "paper, section 1: about 8.2 kg, neutrally buoyant"}
  inertia_x: {value: 0.075, unit: kg m^2, source: "paper: I_x about the CG"}
  inertia_y: {value: 0.48, unit: kg m^2, source: "paper: I_y about the CG"}
  inertia_z: {value: 0.47, unit: kg m^2, source: "paper: I_z about the CG"}
  length: {value: 1.23, unit: m, source: "paper: overall length"}
  width: {value: 0.82, unit: m, source: "paper: overall width, pectoral fins included"}
  height: {value: 0.33, unit: m, source: "paper: overall height"}
  hull_width: {value: 0.32, unit: m, source: "chosen: width left after two 0.25 m fin spans (0.82 - 2 x 0.25)"}

added_mass:
  X_udot: {value: -1.68, unit: kg, source: "paper Table 2 magnitude, Fossen sign"}
  Y_vdot: {value: -21.78, unit: kg, source: "paper Table 2 magnitude, Fossen sign"}
  Z_wdot: {value: -21.40, unit: kg, source: "paper Table 2 magnitude, Fossen sign"}
  K_pdot: {value: -0.0055, unit: kg m^2, source: "paper Table 2 magnitude, Fossen sign"}
  M_qdot: {value: -0.77, unit: kg m^2, source: "paper Table 2 magnitude, Fossen sign"}
  N_rdot: {value: -1.16, unit: kg m^2, source: "paper Table 2 magnitude, Fossen sign"}

damping:
  X_u: {value: -0.24, unit: kg/s, source: "paper Table 2, Fossen sign"}
  Y_v: {value: -41.98, unit: kg/s, source: "paper Table 2, Fossen sign"}
  Z_w: {value: -15.78, unit: kg/s, source: "paper Table 2, Fossen sign"}
  K_p: {value: -0.1, unit: kg m^2/s, source: "chosen: bare-hull skin-friction roll damping, small; the pectoral fins add the dominant roll damping through their local angle of attack"}
  M_q: {value: -3.96, unit: kg m^2/s, source: "chosen: paper's N_r scaled by Z_w/Y_v (-10.53 x 15.78/41.98): pitch and yaw damping come from the same cross-flow over the hull, weighted by plan vs side projection"}
  N_r: {value: -10.53, unit: kg m^2/s, source: "paper Table 2, Fossen sign"}
  X_uu: {value: -2.26, unit: kg/m, source: "paper Table 2, Fossen sign"}
  Y_vv: {value: -13.04, unit: kg/m, source: "paper Table 2, Fossen sign"}
  Z_ww: {value: -22.33, unit: kg/m, source: "paper Table 2, Fossen sign"}
  K_pp: {value: -0.01, unit: kg m^2/rad, source: "chosen: small, for the same reason as K_p"}
  M_qq: {value: -0.89, unit: kg m^2/rad, source: "chosen: paper's N_r|r| scaled by Z_w|w|/Y_v|v| (-0.52 x 22.33/13.04), as for M_q"}
  N_rr: {value: -0.52, unit: kg m^2/rad, source: "paper Table 2, Fossen sign"}

restoring:
  BG: {value: 0.02, unit: m, source: "chosen: battery (Li-Po 14.8 V 5200 mAh) and aluminium cabin sit low; 1-3 cm is usual for small AUVs, 2 cm is 6 % of the 0.33 m height"}

environment:
  rho: {value: 998.0, unit: kg/m^3, source: "paper: water density"}
  g: {value: 9.81, unit: m/s^2, source: "paper"}
  surface_pressure: {value: 101325.0, unit: Pa, source: "standard atmosphere at sea level"}

tail:
  joint1_x: {value: -0.30, unit: m, source: "chosen: the rigid hull carries the control and sensor cabins ahead of the CG and the barycenter device around it; joint 1 sits at its aft bulkhead, 0.30 m behind the CG"}
  link_length: {value: 0.1408, unit: m, source: "calibrated (shark-calibrate): the one tuned value; three equal links giving 1.05 m/s cruise at 1.2 Hz, offset 0, surge-sway-yaw, fins at rest (paper Fig. 8)"}
  link_added_mass: {value: [1.83, 1.37, 0.87], unit: kg, source: "paper Table 2 (printed kg m^2; read as lateral added mass in kg, see model notes section 4)"}
  link_mass: {value: [0.45, 0.35, 0.30], unit: kg, source: "chosen: one waterproof servo (about 0.1-0.2 kg) and shell per link, the caudal fin on link 3; used by the URDF inertials only"}
  caudal_fin_length: {value: 0.12, unit: m, source: "chosen: chord of the caudal fin behind link 3, fills the overall length with the calibrated links (URDF only)"}
  caudal_fin_height: {value: 0.28, unit: m, source: "chosen: span of the caudal fin, a little below the 0.33 m body height (URDF only)"}

pectoral_fins:
  area: {value: 0.025, unit: m^2, source: "chosen: 0.25 m span (from the 0.82 m width), trapezoid of 0.14 m root and 0.06 m tip chord"}
  span: {value: 0.25, unit: m, source: "chosen: (0.82 m width - 0.32 m hull) / 2"}
  x: {value: 0.02, unit: m, source: "chosen: fins mounted on the control cabin, aerodynamic centre just ahead of the CG"}
  y: {value: 0.27, unit: m, source: "chosen: hull half-width 0.16 m + trapezoid centroid 0.108 m from the root"}
  z: {value: 0.03, unit: m, source: "chosen: fins on the lower half of the hull (FRD, +z down)"}
  lift_slope: {value: 2.022, unit: 1/rad, source: "paper CFD fit C_L = 2.022 a - 0.198 at 1 m/s"}
  lift_at_zero: {value: -0.198, unit: "1", source: "paper CFD fit C_L = 2.022 a - 0.198 at 1 m/s"}
  drag_quadratic: {value: 1.125, unit: 1/rad^2, source: "paper CFD fit C_D = 1.125 a^2 - 0.328 a + 0.074"}
  drag_linear: {value: -0.328, unit: 1/rad, source: "paper CFD fit C_D = 1.125 a^2 - 0.328 a + 0.074"}
  drag_at_zero: {value: 0.074, unit: "1", source: "paper CFD fit C_D = 1.125 a^2 - 0.328 a + 0.074; the paper's damping derivatives already hold the fins' drag at rest, so the model adds only C_D(a) - C_D(0)"}
  fit_angle_limit: {value: 35.0, unit: deg, source: "chosen: the fit covers fin angles up to 30 deg; the effective angle is clamped a little beyond, stall is not modelled"}
  mass: {value: 0.10, unit: kg, source: "chosen: thin fin plate with its shaft (URDF only)"}

stabilizer:
  span: {value: 0.20, unit: m, source: "chosen: effective horizontal span of the caudal fin's lobes and the last link. With the tail links' own 0.16 m the Munk moment (Z_wdot - X_udot) u w = 19.7 u w wins and the fins act reversed in 6-DOF (0 deg dives, 30 deg climbs); 0.20 m is the smallest round span with a positive static margin (0.5 rho (pi b^2/2) |x| = 22.6 u w), as the real robot must have since it dives on its fins"}
  x: {value: -0.72, unit: m, source: "chosen: slender-wing lift acts where the span grows, here at the caudal fin root behind the third link (-0.30 - 3 x 0.1408 m)"}
  fit_angle_limit: {value: 35.0, unit: deg, source: "chosen: linear lift clamped beyond 35 deg, stall not modelled"}

barycenter:
  weight_mass: {value: 0.5, unit: kg, source: "chosen: steel slug of about 64 cm^3, 6 % of the robot's mass, part of the 8.2 kg"}
  travel: {value: 0.04, unit: m, source: "chosen: +-40 mm either side of the neutral position; full travel trims the pitch by about 7 deg with BG = 2 cm"}
  home_position: {value: -0.04, unit: m, source: "chosen: limit switch at the aft end of travel; homing runs there, then to 0"}
  screw_lead: {value: 2.0, unit: mm/rev, source: "chosen: T8 lead screw with 2 mm lead, common with small steppers"}
  step_angle: {value: 1.8, unit: deg, source: "chosen: 200-step hybrid stepper (NEMA 11/17 class)"}
  microsteps: {value: 8, unit: "1", source: "chosen: 1/8 microstepping driver, 1.25 um of travel per microstep"}
  max_step_rate: {value: 8000, unit: steps/s, source: "chosen: 10 mm/s travel, well inside a small stepper's pull-out torque at 14.8 V"}
  max_step_acceleration: {value: 16000, unit: steps/s^2, source: "chosen: 20 mm/s^2, reaches full speed in 0.5 s"}
  update_rate: {value: 50.0, unit: Hz, source: "chosen: the device's control loop and state report on the servo frame (20 ms), fast against the 0.5 s acceleration ramp; one rate for every actuator lets lockstep hold once a frame (at 100 Hz it held twice, and the main job took about a third longer)"}

gait:
  amplitudes: {value: [8.5, 23.17, 29.27], unit: deg, source: "paper: gait law amplitudes A_1..A_3"}
  phases: {value: [0.0, -0.802, -1.978], unit: rad, source: "paper: gait law phases phi_1..phi_3 as printed"}
  max_frequency: {value: 1.2, unit: Hz, source: "paper: servo limit on the tail-beat frequency"}
  max_offset: {value: 12.0, unit: deg, source: "paper: geometric limit on the offset"}
  offset_ramp_rate: {value: 10.0, unit: deg/s, source: "chosen: a full-range offset change in 1.2 s, slow against the servo slew so the servos keep tracking"}

joint_servo:
  angle_limit: {value: 45.0, unit: deg, source: "chosen: covers the gait peak 12 + 29.27 deg with margin"}
  rate_limit: {value: 460.0, unit: deg/s, source: "chosen: a 0.13 s/60 deg high-torque waterproof servo"}
  time_constant: {value: 0.03, unit: s, source: "chosen: first-order lag of a hobby-class digital servo's position loop"}
  update_rate: {value: 50.0, unit: Hz, source: "standard servo PWM frame of 20 ms"}

fin_servo:
  angle_limit: {value: 30.0, unit: deg, source: "chosen: the paper studies fin angles up to 30 deg"}
  rate_limit: {value: 460.0, unit: deg/s, source: "chosen: same servo class as the tail"}
  time_constant: {value: 0.03, unit: s, source: "chosen: same servo class as the tail"}
  update_rate: {value: 50.0, unit: Hz, source: "standard servo PWM frame of 20 ms"}

# Sensors: each modelled on a representative part of its class (model notes section 9).
imu:
  rate: {value: 100.0, unit: Hz, source: "Bosch BNO055 datasheet: fusion output rate in NDOF mode"}
  accel_range: {value: 39.2266, unit: m/s^2, source: "BNO055: +-4 g accelerometer range used by the fusion modes"}
  accel_resolution: {value: 0.01, unit: m/s^2, source: "BNO055 datasheet: 1 m/s^2 = 100 LSB"}
  accel_noise_density: {value: 150.0, unit: ug/sqrt(Hz), source: "BNO055 datasheet: accelerometer noise density"}
  accel_bias: {value: 0.05, unit: m/s^2, source: "chosen: residual offset after the module's calibration, well inside the datasheet's zero-g offset band"}
  accel_bias_random_walk: {value: 0.0005, unit: m/s^3/sqrt(Hz), source: "chosen: typical of consumer MEMS accelerometers; the datasheet gives no figure"}
  gyro_range: {value: 2000.0, unit: deg/s, source: "BNO055 datasheet: +-2000 deg/s"}
  gyro_resolution: {value: 0.0625, unit: deg/s, source: "BNO055 datasheet: 1 deg/s = 16 LSB"}
  gyro_noise_density: {value: 0.014, unit: deg/s/sqrt(Hz), source: "BNO055 datasheet: gyroscope noise density"}
  gyro_bias: {value: 0.1, unit: deg/s, source: "chosen: residual zero-rate offset after the fusion's online calibration"}
  gyro_bias_random_walk: {value: 0.002, unit: deg/s^2/sqrt(Hz), source: "chosen: typical of consumer MEMS gyroscopes; the datasheet gives no figure"}
  mag_range: {value: 1300.0, unit: uT, source: "BNO055 datasheet: magnetometer x/y range"}
  mag_resolution: {value: 0.0625, unit: uT, source: "BNO055 datasheet: 1 uT = 16 LSB"}
  mag_noise: {value: 0.6, unit: uT, source: "chosen: about twice the magnetometer's 0.3 uT resolution"}
  orientation_noise: {value: 0.5, unit: deg, source: "chosen: estimate of the fusion output's jitter at rest"}
  latency: {value: 10.0, unit: ms, source: "chosen: one fusion period"}
  x: {value: 0.05, unit: m, source: "chosen: IMU board in the control cabin, just ahead of the CG"}
  z: {value: 0.0, unit: m, source: "chosen: on the CG's level"}

depth_sensor:
  rate: {value: 20.0, unit: Hz, source: "TE MS5837-30BA datasheet: a pressure plus temperature conversion at OSR 8192 takes about 40 ms; 20 Hz leaves margin"}
  range_max: {value: 30.0, unit: bar, source: "MS5837-30BA datasheet: 0 to 30 bar absolute"}
  resolution: {value: 0.2, unit: mbar, source: "MS5837-30BA datasheet: 0.2 mbar at OSR 8192"}
  noise: {value: 0.2, unit: mbar, source: "chosen: RMS noise of the order of the resolution"}
  bias: {value: 10.0, unit: mbar, source: "chosen: residual offset (about 10 cm of water) after zeroing at the surface"}
  latency: {value: 40.0, unit: ms, source: "MS5837-30BA: two conversions at OSR 8192"}
  x: {value: 0.35, unit: m, source: "chosen: sensor cabin in the nose"}
  z: {value: 0.0, unit: m, source: "chosen: on the CG's level"}

altimeter:
  rate: {value: 10.0, unit: Hz, source: "chosen: a ping every 100 ms, fine for a 30 m range (Blue Robotics Ping echosounder class)"}
  range_min: {value: 0.5, unit: m, source: "Blue Robotics Ping technical guide (30 m version): minimum range"}
  range_max: {value: 30.0, unit: m, source: "Blue Robotics Ping technical guide: 30 m range"}
  beam_width: {value: 30.0, unit: deg, source: "Blue Robotics Ping technical guide: 30 deg beam"}
  resolution: {value: 0.01, unit: m, source: "chosen: reported distance in 1 cm steps"}
  noise_fraction: {value: 0.005, unit: "1", source: "chosen: 0.5 % of range, the class's stated resolution"}
  dropout_probability: {value: 0.02, unit: "1", source: "chosen: 2 % of pings lose the bottom lock"}
  latency: {value: 50.0, unit: ms, source: "chosen: processing after the echo"}
  x: {value: 0.30, unit: m, source: "chosen: sensor cabin, looking down"}
  z: {value: 0.12, unit: m, source: "chosen: on the belly of the hull"}

# Power (model notes section 1: "Li-Po battery 14.8 V 5200 mAh").
battery:
  cells: {value: 4, unit: "1", source: "model notes section 1: 14.8 V is four Li-Po cells of 3.7 V nominal in series (4S)"}
  capacity: {value: 5200, unit: mAh, source: "model notes section 1: 5200 mAh"}
  cell_ocv: {value: [3.30, 3.60, 3.69, 3.74, 3.77, 3.81, 3.85, 3.91, 3.98, 4.07, 4.20], unit: V, source: "chosen: resting voltage of a LiCoO2 polymer cell at 0 to 100 % charge in 10 % steps; the shape of the manufacturers' 0.2 C discharge curves: 4.20 V full, 3.7 V nominal near 30 %, storage 3.8 V near 45 %, a steep knee below 10 %, 3.3 V empty (above the 3.0 V cut-off)"}
  cell_resistance: {value: 8.0, unit: mohm, source: "chosen: DC internal resistance of a 5 Ah 25 to 35 C hobby Li-Po cell (3 to 10 mohm when new)"}

electrical:
  base_load: {value: 1.5, unit: W, source: "chosen: STM32F4 at 168 MHz (about 0.3 W), BNO055 (about 0.04 W), MS5837, Blue Robotics Ping (5 V, up to 100 mA: 0.5 W), stepper driver logic, through a DC-DC converter of about 85 % efficiency"}
  servo_idle: {value: 0.06, unit: W, source: "chosen: a digital servo's quiescent current, about 10 mA at 6 V, for each of the five servos"}
  servo_efficiency: {value: 0.5, unit: "1", source: "chosen: brushed motor and spur gearbox of a hobby servo, 40 to 60 % from battery to shaft; braking a load costs current as driving it does"}
  stepper_moving: {value: 5.0, unit: W, source: "chosen: a NEMA 17 class stepper at about 1 A per phase, 2 phases, 2.5 ohm coils, driven while the weight moves"}
  stepper_holding: {value: 0.5, unit: W, source: "chosen: a lead screw holds the weight by itself, so the driver drops to a small standby current between moves"}

# The tail in the oncoming flow and the speed scaling of the hull's derivatives: the candidate
# turning physics of docs/turning.md. A formulation uses each only where its switch says so.
tail_flow:
  cross_flow_drag: {value: 1.17, unit: "1", source: "Hoerner, Fluid-Dynamic Drag (1965), ch. 3: a flat plate of aspect ratio near 1 broadside to the flow has C_D about 1.17 (1.98 in two dimensions); the links' lateral areas follow from their added masses (pi rho h^2 L / 4 per link), the caudal fin's from its chord and height as a triangle"}
  reference_speed: {value: 1.0, unit: m/s, source: "chosen: the speed Table 2's linear derivatives are read at, the paper's CFD inflow speed (its fin fits are at 1 m/s); the table does not state its own"}

# Two named formulations of the one implementation (model notes sections 3-5; docs/turning.md).
# paper: the equations as published with the errata fixed, run with the paper's frozen degrees of
# freedom; emulator: the simulator's physics, bounded in 6-DOF. Each has its own calibrated link length:
# the emulator's is tail.link_length (the robot's), the paper's paper_link_length.
formulations:
  paper_link_length: {value: 0.3449, unit: m, source: "calibrated (shark-calibrate --formulation paper --closest --longest 0.6): with the fins' whole rest drag no link length reaches 1.05 m/s at 1.2 Hz (offset 0, surge-sway-yaw, fins at 0 deg); this one gives the fastest, 1.037 m/s, within 1.2 % of it. Three such links are longer than the robot: the published equations do not reach their own figure with a tail that fits"}
  paper:
    fin_local_flow: {value: false, source: "paper: alpha_pi 'represents the angle of pectoral fin', the geometric angle"}
    fin_rest_drag_in_hull: {value: false, source: "paper: Table 2 computed 'neglecting the effects of pectoral fins', so the fins add their whole C_D(alpha)"}
    stabilizer: {value: false, source: "paper: no aft lifting surface"}
    free_surface: {value: false, source: "paper: always submerged"}
    six_dof: {value: false, source: "paper: horizontal cases in surge-sway-yaw, vertical ones with roll and pitch frozen; unstable in pitch in 6-DOF (model notes section 3)"}
    tail_cross_flow: {value: false, source: "paper: Lighthill reactive force alone"}
    tail_trailing_edge: {value: false, source: "paper: Lighthill reactive force alone"}
    speed_scaled_derivatives: {value: false, source: "paper: Table 2's constant derivatives"}
  emulator:
    fin_local_flow: {value: true, source: "chosen: a fin meets the flow at its angle minus the local flow angle, which keeps the 6-DOF pitch stable (model notes section 5)"}
    fin_rest_drag_in_hull: {value: true, source: "chosen: the emulator reads Table 2 as whole-robot figures with the fins at rest"}
    stabilizer: {value: true, source: "chosen: the aft lifting surface that gives the positive static margin (stabilizer.span)"}
    free_surface: {value: true, source: "chosen: a rising shark floats awash instead of leaving the water"}
    six_dof: {value: true, source: "model notes section 3: the emulator runs all six degrees of freedom"}
    tail_cross_flow: {value: false, source: "not adopted (docs/turning.md): with speed-scaled derivatives it turns at 1.33 BL at 0.2 Hz, 12 deg, about the same at every frequency, but its yaw recoil rolls the 6-DOF shark to 8.9 deg (bound 5) and pitches it to 40 deg in the 1.2 Hz, 30 deg dive (bound 30), for want of a sourced roll damping"}
    tail_trailing_edge: {value: false, source: "not adopted (docs/turning.md): bounded in 6-DOF, but the trend with frequency stays reversed (16.8 BL at 0.2 Hz, 1.6 at 1.2 Hz) and it is a second thrust mechanism: its calibrated 0.101 m links would put the stabilizer where its static margin no longer beats the Munk moment"}
    speed_scaled_derivatives: {value: false, source: "not adopted (docs/turning.md): alone the turn pirouettes (0.41 BL at 12 deg from 0.6 Hz) and the 1.2 Hz, 30 deg dive rolls 6.9 deg; with the cross flow see tail_cross_flow"}
