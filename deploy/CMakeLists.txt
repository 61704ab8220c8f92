# Installation of what a deployment needs besides the executables (each
# process's own CMakeLists installs those into ${CMAKE_INSTALL_BINDIR}):
#   share/teleop/scenarios/*.yaml       the scenarios
#   share/teleop/teleop_plot.gp         the plot's gnuplot script (launch/plot.hpp)
#   share/teleop/cyclonedds/*.xml       the Cyclone DDS profiles
#   share/teleop/pki/make-pki.sh        the DDS Security PKI script
#   share/teleop/systemd/site.env.example
#   share/doc/teleop/deploy.md
#   libexec/teleop/teleop-service       what the units run
#   lib/systemd/system/teleop-<process>@.service
# The units and teleop-service name absolute paths; they are filled in at
# install time, so `cmake --install build --prefix DIR` gets them right.

set(TELEOP_SYSTEMD_UNITDIR "lib/systemd/system" CACHE STRING
    "Where to install the systemd units (relative: under the install prefix)")

set(teleop_share ${CMAKE_INSTALL_DATADIR}/teleop)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios/ DESTINATION ${teleop_share}/scenarios
        FILES_MATCHING PATTERN "*.yaml")
file(GLOB teleop_profiles CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cyclonedds/*.xml)
install(FILES ${teleop_profiles} DESTINATION ${teleop_share}/cyclonedds)
install(PROGRAMS pki/make-pki.sh DESTINATION ${teleop_share}/pki)
install(FILES ${PROJECT_SOURCE_DIR}/launch/plot/teleop_plot.gp DESTINATION ${teleop_share})
install(FILES systemd/site.env.example DESTINATION ${teleop_share}/systemd)
install(FILES ${PROJECT_SOURCE_DIR}/docs/deploy.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

# Filled in at install time, when CMAKE_INSTALL_PREFIX is final. Paths that
# are relative are taken under the prefix (GNUInstallDirs' *_FULL_* would be
# fixed at configure time).
set(teleop_units plant_sim master_node slave_node function_coordinator)
set(teleop_gen ${CMAKE_CURRENT_BINARY_DIR}/generated)
install(CODE "
  function(teleop_full out dir)
    if(IS_ABSOLUTE \"\${dir}\")
      set(\${out} \"\${dir}\" PARENT_SCOPE)
    else()
      set(\${out} \"\${CMAKE_INSTALL_PREFIX}/\${dir}\" PARENT_SCOPE)
    endif()
  endfunction()
  teleop_full(TELEOP_BINDIR \"${CMAKE_INSTALL_BINDIR}\")
  teleop_full(TELEOP_DATADIR \"${teleop_share}\")
  teleop_full(TELEOP_DOCDIR \"${CMAKE_INSTALL_DOCDIR}\")
  teleop_full(teleop_libexec \"${CMAKE_INSTALL_LIBEXECDIR}\")
  set(TELEOP_RUNNER \"\${teleop_libexec}/teleop/teleop-service\")
  configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/systemd/teleop-service.sh\"
                 \"${teleop_gen}/teleop-service\" @ONLY)
  foreach(p ${teleop_units})
    configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/systemd/teleop-\${p}@.service\"
                   \"${teleop_gen}/teleop-\${p}@.service\" @ONLY)
  endforeach()
")
install(PROGRAMS ${teleop_gen}/teleop-service DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/teleop)
foreach(p ${teleop_units})
  install(FILES ${teleop_gen}/teleop-${p}@.service DESTINATION ${TELEOP_SYSTEMD_UNITDIR})
endforeach()
