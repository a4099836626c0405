# ipamacs::identification — placeholder until its issue lands; an INTERFACE target so the
# dependency graph is already fixed.
add_library(ipamacs_identification INTERFACE)
add_library(ipamacs::identification ALIAS ipamacs_identification)
target_include_directories(ipamacs_identification INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(ipamacs_identification INTERFACE ipamacs::model Eigen3::Eigen Ceres::ceres)
