# ipamacs::identification — models from logged data: log tables, ARX (Eigen), motor
# parameters from sine responses (Ceres), servo-filter check, sensor calibration, rig keys from
# logged runs (the control program on the simulated rig, NLopt; docs/protocols.md#rig-fit).
add_library(ipamacs_identification arx.cpp calibration_segmentation.cpp log_table.cpp motor_fit.cpp
            fit_gates.cpp motor_rig_file.cpp periodogram.cpp rig_fit.cpp rig_overlay.cpp
            polynomial_fit.cpp sensor_calibration.cpp sensor_calibration_report.cpp servo_check.cpp)
add_library(ipamacs::identification ALIAS ipamacs_identification)
target_include_directories(ipamacs_identification PUBLIC ${IPAMACS_INCLUDES})
target_link_libraries(ipamacs_identification PUBLIC ipamacs::model ipamacs::core ipamacs::controller ipamacs::hw_sim
                      PRIVATE Eigen3::Eigen Ceres::ceres NLopt::nlopt Threads::Threads)
