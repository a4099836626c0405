# ipamacs::controller — the control program: pattern and calibration files,
# expressions (muparser), operation modes, force PID. Knows only hw/ interfaces.
add_library(ipamacs_controller
  expression.cpp
)
add_library(ipamacs::controller ALIAS ipamacs_controller)
target_include_directories(ipamacs_controller PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ipamacs_controller PUBLIC ipamacs::hw PRIVATE muparser::muparser)
