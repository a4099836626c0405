# The package (docs/packaging.md): `cmake --install BUILD --prefix PREFIX` puts
#   PREFIX/bin/ipamacs                                 the CLI
#   PREFIX/lib/libipamacs_*.a                          the libraries
#   PREFIX/include/ipamacs/<folder>/*.h                their headers (#include "model/rig.h")
#   PREFIX/share/ipamacs/data/                         rig files, patterns, calibrations, …
#   PREFIX/lib/cmake/ipamacs/ipamacsConfig*.cmake      find_package(ipamacs 0.1)
# and a downstream project links the namespaced targets (ipamacs::controller, ipamacs::hw_sim,
# …; examples/downstream/).
include(CMakePackageConfigHelpers)

set(IPAMACS_EXPORTED core core_toml pmd rig_table model hw hw_sim hw_analog hw_gcs
    hw_gcs_emulator hw_comedi hw_comedi_config hw_rig controller session identification tuning
    experiments)
set(_ipamacs_targets)
foreach(name IN LISTS IPAMACS_EXPORTED)
  set_target_properties(ipamacs_${name} PROPERTIES EXPORT_NAME ${name})
  list(APPEND _ipamacs_targets ipamacs_${name})
endforeach()
install(TARGETS ${_ipamacs_targets} EXPORT ipamacsTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY core pmd model hw controller session identification tuning experiments
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ipamacs
        FILES_MATCHING PATTERN "*.h")
install(DIRECTORY data DESTINATION ${CMAKE_INSTALL_DATADIR}/ipamacs)
install(EXPORT ipamacsTargets NAMESPACE ipamacs::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ipamacs)

set(IPAMACS_DATA_ROOT ${CMAKE_INSTALL_DATADIR}/ipamacs)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/ipamacsConfig.cmake.in
  ${PROJECT_BINARY_DIR}/ipamacsConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ipamacs
  PATH_VARS IPAMACS_DATA_ROOT)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ipamacsConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ipamacsConfig.cmake ${PROJECT_BINARY_DIR}/ipamacsConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ipamacs)
