# Parameters of sim_bridge_node, including the predator scenario (scenario.*).
/**/sim_bridge_node:
  ros__parameters:
    mode: realtime          # realtime (14 Hz wall clock) or lockstep (as fast as the graph answers)
    rate_hz: 14.0
    physics_hz: 240.0
    gui: false
    seed: 0
    lockstep_timeout_s: 2.0
    command_timeout_s: 0.5
    stop_when_finished: true
    scenario.enabled: true
