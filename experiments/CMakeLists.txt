# ipamacs::experiments — placeholder until its issue lands; an INTERFACE target so the
# dependency graph is already fixed.
add_library(ipamacs_experiments INTERFACE)
add_library(ipamacs::experiments ALIAS ipamacs_experiments)
target_include_directories(ipamacs_experiments INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(ipamacs_experiments INTERFACE ipamacs::tuning ipamacs::identification)
