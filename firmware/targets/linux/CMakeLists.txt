# flyshift-tcu: the firmware as a Linux process on SocketCAN (DESIGN.md §2: a thin target
# main around the target-independent flyshift::firmware). Host code: Linux headers, the heap
# and exceptions at start-up; the stepping loops allocate nothing.
#   flyshift::tcu_linux  calibration files (TOML), the TCU on a bus (real-time stepper, HIL
#                        lockstep session), the loops, the status lines; for the tests too.
#   flyshift-tcu         the program (README.md here: options, deployment).
# Installed (cmake --install, and the .deb that CPack makes from it): bin/flyshift-tcu,
# share/flyshift/calibration/default.toml and the systemd template unit flyshift-tcu@.service.
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux")
  return()  # a cross build for a microcontroller has its own target main
endif()
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
include(GNUInstallDirs)

add_library(flyshift_tcu_linux STATIC
  src/calibration_file.cpp
  src/latency_histogram.cpp
  src/tcu_port.cpp
  src/loops.cpp
  src/status.cpp)
add_library(flyshift::tcu_linux ALIAS flyshift_tcu_linux)
target_include_directories(flyshift_tcu_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flyshift_tcu_linux
  PUBLIC flyshift::firmware flyshift::hal flyshift::can
  PRIVATE tomlplusplus::tomlplusplus flyshift::warnings)

add_executable(flyshift-tcu src/main.cpp)
target_link_libraries(flyshift-tcu PRIVATE flyshift::tcu_linux flyshift::hal_linux CLI11::CLI11
                                           flyshift::warnings)

set(FLYSHIFT_TCU_DEFAULT_CALIBRATION ${CMAKE_CURRENT_SOURCE_DIR}/calibration/default.toml
    CACHE INTERNAL "the calibration file flyshift-tcu ships")

# --- Deployment -------------------------------------------------------------------------
# cmake --install (component tcu): the program, the default calibration and the systemd
# template unit; the unit names the installed paths, so it is written at install time, when
# the prefix is known (cmake --install --prefix, or CPack's /usr).
set(FLYSHIFT_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING
    "where flyshift-tcu@.service goes, relative to the install prefix")
install(TARGETS flyshift-tcu RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tcu)
install(FILES calibration/default.toml
        DESTINATION ${CMAKE_INSTALL_DATADIR}/flyshift/calibration COMPONENT tcu)
set(flyshift_tcu_unit ${CMAKE_CURRENT_BINARY_DIR}/install/flyshift-tcu@.service)
install(CODE "
  set(FLYSHIFT_TCU_BINDIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
  set(FLYSHIFT_TCU_CALIBRATION_DIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/flyshift/calibration\")
  configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/systemd/flyshift-tcu@.service.in\"
                 \"${flyshift_tcu_unit}\" @ONLY)
" COMPONENT tcu)
install(FILES ${flyshift_tcu_unit} DESTINATION ${FLYSHIFT_SYSTEMD_UNIT_DIR} COMPONENT tcu)

# cpack -G DEB (in the build directory): flyshift-tcu_<version>_<arch>.deb with the tcu
# component under /usr, its shared-library dependencies (dpkg-shlibdeps, from dpkg-dev; a
# fixed list without it) and iproute2 for the unit's `ip link`. Maintainer scripts reload
# systemd and stop the running instances on removal.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME flyshift-tcu)
set(CPACK_PACKAGE_VENDOR flyshift)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "TCU firmware for a flywheel-assisted AMT, as a Linux process on SocketCAN")
set(CPACK_PACKAGE_DESCRIPTION "flyshift-tcu runs the transmission control unit of a flywheel-assisted
automated manual transmission on a SocketCAN interface: in real time at
1 kHz, or in lockstep with a plant simulator. With the default calibration
and the systemd template unit flyshift-tcu@.service (instance: the CAN
interface, e.g. flyshift-tcu@can0).")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_INSTALL_CMAKE_PROJECTS "${CMAKE_BINARY_DIR};${PROJECT_NAME};tcu;/")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "flyshift maintainers <maintainers@flyshift.invalid>")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
find_program(FLYSHIFT_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(FLYSHIFT_DPKG_SHLIBDEPS)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
  set(CPACK_DEBIAN_PACKAGE_DEPENDS iproute2)
else()
  # Without dpkg-dev: the libraries a release build links, unversioned.
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "iproute2, libc6, libgcc-s1, libstdc++6, libtomlplusplus3")
endif()
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/packaging/postinst
    ${CMAKE_CURRENT_SOURCE_DIR}/packaging/prerm
    ${CMAKE_CURRENT_SOURCE_DIR}/packaging/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_STRIP_FILES ON)
include(CPack)
