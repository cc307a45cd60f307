airloads_node:
  ros__parameters:
    # model step and publication rate [Hz]
    rate_hz: 1000.0
    # chord c [m]
    chord: 0.3
    # speed of sound a [m/s]
    speed_of_sound: 340.3
    # lift-curve slope [1/rad]: 0 = linear theory 2 pi/beta, a number, or a Mach table [mach, slope, mach, slope, ...]
    cn_alpha: 0.0
    # aerodynamic centre [fraction of chord]: a number or a Mach table [mach, x_ac, ...]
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
    # an input older than this is stale [s]
    input_timeout: 0.5
    # on a stale input: hold its last value and keep publishing, or stop publishing until it is fresh
    stale_policy: 'hold'
    # |alpha| above this warns: the model has no dynamic stall [rad]
    alpha_attached_max: 0.2617993877991494
    # also publish cn, cm, cc, cd as four Float64 topics (the combined airloads message is always published)
    publish_separate: true
    # input and output QoS: reliable (depth qos_depth) or sensor_data (best effort)
    qos: 'reliable'
    # history depth of the reliable QoS
    qos_depth: 10
    # thread: a dedicated thread sleeping to absolute deadlines; timer: a ROS timer (always used with use_sim_time)
    tick_source: 'thread'
    # executor spinning subscriptions and services: events (rclpy.experimental.EventsExecutor) or single (SingleThreaded)
    executor: 'events'
    # tick thread wakes this early and spins to the deadline [us]
    wake_early_us: 100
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
