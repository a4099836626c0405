# ipamacs::identification — models from logged data: log tables, ARX (Eigen), motor
# parameters from sine responses (Ceres), servo-filter check, sensor calibration.
add_library(ipamacs_identification arx.cpp calibration_segmentation.cpp log_table.cpp motor_fit.cpp
            motor_rig_file.cpp periodogram.cpp
            polynomial_fit.cpp sensor_calibration.cpp sensor_calibration_report.cpp servo_check.cpp)
add_library(ipamacs::identification ALIAS ipamacs_identification)
target_include_directories(ipamacs_identification PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ipamacs_identification PUBLIC ipamacs::model ipamacs::core PRIVATE Eigen3::Eigen Ceres::ceres)
