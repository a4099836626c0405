# ipamacs::model — physics of the rig: drive ODE (SUNDIALS), the stage (the motion card of
# ipamacs::pmd driving it), rig-file parameters (toml++).
# ipamacs::rig_table — the rig file as a merged TOML table (model/rig_table.h), without the
# model: what the hardware sections' readers (hw/comedi's [daq], hw/rig) need.
add_library(ipamacs_rig_table rig_table.cpp)
add_library(ipamacs::rig_table ALIAS ipamacs_rig_table)
target_include_directories(ipamacs_rig_table PUBLIC ${IPAMACS_INCLUDES})
target_link_libraries(ipamacs_rig_table PUBLIC ipamacs::core_toml tomlplusplus::tomlplusplus)

add_library(ipamacs_model
  adc.cpp
  backlash.cpp
  command_path.cpp
  dead_zone.cpp
  environment.cpp
  force_sensor.cpp
  damped_oscillator.cpp
  friction.cpp
  leadscrew_drive.cpp
  low_pass_filter.cpp
  linear_drive_solution.cpp
  open_loop.cpp
  ode_solver.cpp
  rig.cpp
  rig_file.cpp
  sensor_noise.cpp
  stage.cpp
)
add_library(ipamacs::model ALIAS ipamacs_model)
target_include_directories(ipamacs_model PUBLIC ${IPAMACS_INCLUDES})
target_link_libraries(ipamacs_model
  PUBLIC ipamacs::pmd ipamacs::core ipamacs::core_toml ipamacs::rig_table tomlplusplus::tomlplusplus
  PRIVATE Eigen3::Eigen
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared)
