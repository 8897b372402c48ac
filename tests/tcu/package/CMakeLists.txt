# The deployment: cmake --install of the tcu component and the .deb that cpack makes of it,
# checked with dpkg-deb (contents, control fields, the unit's paths).
find_program(FLYSHIFT_DPKG_DEB dpkg-deb)
if(NOT FLYSHIFT_DPKG_DEB)
  message(STATUS "tests/tcu/package: no dpkg-deb, the package test is left out")
  return()
endif()
add_test(NAME tcu.package
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-package.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/work ${PROJECT_VERSION})
set_tests_properties(tcu.package PROPERTIES TIMEOUT 600)
set_property(DIRECTORY PROPERTY LABELS package tcu)
