# ipamacs::controller — the control program: pattern and calibration files,
# expressions (muparser), operation modes, force PID. Knows only hw/ interfaces.
add_library(ipamacs_controller
  calibration_file.cpp
  control_program.cpp
  expression.cpp
  force_pid.cpp
  in_flight_commands.cpp
  surface_feedforward.cpp
  gains_file.cpp
  log_writer.cpp
  pattern_file.cpp
  period_safety.cpp
  smoothing.cpp
  threaded_log_writer.cpp
  position_tracking.cpp
  velocity_correction.cpp
)
add_library(ipamacs::controller ALIAS ipamacs_controller)
target_include_directories(ipamacs_controller PUBLIC ${IPAMACS_INCLUDES})
target_link_libraries(ipamacs_controller PUBLIC ipamacs::hw ipamacs::core PRIVATE ipamacs::core_toml muparser::muparser Threads::Threads)
