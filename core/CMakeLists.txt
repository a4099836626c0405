# ipamacs::core — header-only helpers with no dependency, below every other folder: the
# bounded reading of input files (input_file.h), the force-sensor calibration and its law
# (force_calibration.h), R² (r_squared.h) and the number formatter (number_format.h), each
# written once and used by model/, controller/, identification/, hw/ and the layers above.
add_library(ipamacs_core INTERFACE)
add_library(ipamacs::core ALIAS ipamacs_core)
target_include_directories(ipamacs_core INTERFACE ${PROJECT_SOURCE_DIR})
