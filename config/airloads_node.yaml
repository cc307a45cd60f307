# airloads_node with every parameter at its default (ROS 2 parameter file).
# Keyed '/**:' so that every node, in any namespace, reads it (ros2 run, launch,
# __ns:=/wing1); give several nodes one file with /**/airloads_node: instead.
# Stack files: --params-file airloads_node.yaml --params-file measured_tables.yaml
# (the later file wins; every parameter has one type, so they combine).
/**:
  ros__parameters:
    # model step and publication rate [Hz]
    rate_hz: 1000.0
    # chord c [m]
    chord: 0.3
    # speed of sound a [m/s]
    speed_of_sound: 340.3
    # lift-curve slope [1/rad]; 0 = linear theory 2 pi/beta (unused while cn_alpha_table is set)
    cn_alpha: 0.0
    # aerodynamic centre [fraction of chord] (unused while x_ac_table is set)
    x_ac: 0.25
    # factor on the noncirculatory time constants (0.75 paper, 1 theory)
    kr: 0.75
    # lowest accepted Mach number [-]
    mach_min: 0.05
    # highest accepted Mach number [-]
    mach_max: 0.95
    # state on start and reset: steady (equilibrium with the first inputs) or rest (zero lags: the first inputs act as a step)
    initial: 'steady'
    # pitch rate from the 'q' topic, or 'derivative' of alpha between ticks (alpha_dot c / V)
    q_source: 'topic'
    # topics: Float64 'alpha', 'q', 'mach'; stamped: sensor_msgs/JointState on 'inputs' with names alpha, mach, q; joint_states: ros2_control 'joint_states' (pitch and plunge joints)
    input_mode: 'topics'
    # joint_states: revolute pitch joint (position theta [rad], nose up positive)
    pitch_joint: 'pitch'
    # joint_states: prismatic plunge joint (position h [m], up positive); '' = none
    plunge_joint: ''
    # joint_states: pitch axis [fraction of chord from the leading edge]
    pitch_axis: 0.25
    # joint_states: incidence at theta = 0 [rad]
    alpha_offset: 0.0
    # joint_states: fixed Mach number [-]; 0 = take the 'mach' topic
    mach: 0.0
    # stamped, joint_states: a tick at t evaluates the inputs at t - input_delay by interpolation and stamps the loads so [s] (diagnostics report the delay that would cover 99.9 % of the samples)
    input_delay: 0.002
    # stamped, joint_states: when no sample reaches t - input_delay, extrapolate (on time, up to extrapolation_limit past the newest sample; re-stepped with the true inputs when they arrive), hold the newest and step on time, or wait for the samples and step (and publish) that instant late, for at most input_timeout
    underrun_policy: 'extrapolate'
    # stamped, joint_states with underrun_policy extrapolate: how far past the newest sample the inputs are extrapolated; beyond, they are held (counted) [s]
    extrapolation_limit: 0.01
    # stamped, joint_states with underrun_policy extrapolate and hermite interpolation: past the newest sample, a linear prediction fitted over the last 128 samples (where it predicted the latest samples better than the cubic; else the cubic), the cubic Hermite of the last interval continued, or its Taylor polynomial of order 2 or 1
    extrapolation: 'prediction'
    # stamped (q topic), joint_states (with velocities): between two samples cubic Hermite in alpha (theta, h) with the rates the samples carry, O(dt^4), and the model steps with a cubic hold; or linear in each value, O(dt^2) (samples without rates are always linear)
    interpolation: 'hermite'
    # stamped, joint_states: a sample stamped further than this in the future is rejected (clocks out of sync) [s]
    clock_tolerance: 0.05
    # an input older than this is stale [s]
    input_timeout: 0.5
    # on a stale input: hold its last value and keep publishing, or stop publishing until it is fresh
    stale_policy: 'hold'
    # |alpha| above this warns: the model has no dynamic stall [rad] (with stall_table: alpha beyond the table warns instead)
    alpha_attached_max: 0.2617993877991494
    # also publish cn, cm, cc, cd as four Float64 topics (the combined airloads message is always published)
    publish_separate: true
    # history depth of the input and output topics (1000: a sender catching up 1 s at 1 kHz loses no sample)
    qos_depth: 1000
    # thread: a dedicated thread sleeping to absolute deadlines; timer: a ROS timer (always used with use_sim_time)
    tick_source: 'thread'
    # executor spinning subscriptions and services: events (rclpy.experimental.EventsExecutor) or single (SingleThreaded)
    executor: 'events'
    # tick thread wakes this early and spins to the deadline [us]
    wake_early_us: 100
    # a tick later than this (a stall, a /clock jump forward) is not caught up period by period: the model steps one period from its state, the skipped instants are counted and reported (ERROR); a /clock going back restarts the tick grid there, likewise [s]
    max_catch_up: 1.0
    # SCHED_FIFO priority of the tick thread, 0 = off (falls back with a warning where the OS refuses)
    realtime_priority: 0
    # period of /diagnostics [s]
    diagnostics_period: 1.0
    # log to this MCAP file (a folder: a new file in it per run); '' = off
    mcap_path: ''
    # messages the MCAP writer may queue before it drops (counted in diagnostics)
    log_queue: 20000
    # finish an MCAP chunk at least this often: the most data a crash can lose [s]
    log_flush_period: 1.0
    # measured lift-curve slopes [mach, slope, mach, slope, ...] [-, 1/rad], interpolated in Mach; each slope in (0, 100] as cn_alpha; empty = use cn_alpha
    cn_alpha_table: []
    # measured aerodynamic centres [mach, x_ac, ...] [-], each in [0, 1] as x_ac; empty = use x_ac
    x_ac_table: []
    # QoS of the input subscriptions: best_effort accepts reliable and best-effort publishers
    input_reliability: 'best_effort'
    # QoS of the published loads
    output_reliability: 'reliable'
    # |alpha| above this is rejected like NaN [rad]
    alpha_limit: 3.141592653589793
    # |q| above this is rejected like NaN [-]; q = alpha_dot c / V (harmonic pitch: q = 2 k amplitude, so 1 covers k = 1 at 0.5 rad)
    q_limit: 1.0
    # air density for the wrench topic [kg/m^3]; 0 = no wrench
    density: 0.0
    # span the wrench acts on [m]; 0 = no wrench
    span: 0.0
    # diagnostics hardware_id; '' = the node's fully qualified name
    hardware_id: ''
    # diagnostics warn when the achieved rate is below the target by more than this fraction [-]
    rate_margin: 0.05
    # airfoil table (YAML, CSV or AeroDyn file) for the Beddoes-Leishman stall model, e.g. config/airfoils/naca0012.yaml; '' = attached flow only
    stall_table: ''
