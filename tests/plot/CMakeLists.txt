# System tests of tools/plot/flyshift-plot (tests/plot/test_flyshift_plot.py, unittest): each
# TestCase class is one ctest test, plot.<Class>. They run on Debian's /usr/bin/python3,
# whose python3-matplotlib the tool is written for, and find the tool through FLYSHIFT_PLOT.
find_program(FLYSHIFT_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
set(flyshift_plot_tests ${CMAKE_CURRENT_SOURCE_DIR}/test_flyshift_plot.py)

# The groups are read from the test file, so a new class becomes a test at the next
# configure (which editing the file triggers); ToolTestCase is the shared base, no group.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${flyshift_plot_tests})
file(STRINGS ${flyshift_plot_tests} flyshift_plot_classes REGEX "^class [A-Za-z0-9_]+\\(")
list(TRANSFORM flyshift_plot_classes REPLACE "^class ([A-Za-z0-9_]+)\\(.*$" "\\1")
list(REMOVE_ITEM flyshift_plot_classes ToolTestCase)
if(NOT flyshift_plot_classes)
  message(FATAL_ERROR "no TestCase classes found in ${flyshift_plot_tests}")
endif()

foreach(group IN LISTS flyshift_plot_classes)
  add_test(NAME plot.${group}
    COMMAND ${FLYSHIFT_SYSTEM_PYTHON} ${flyshift_plot_tests} -v ${group}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # MPLCONFIGDIR: matplotlib's font cache in the build tree, not in the user's home.
  set_tests_properties(plot.${group} PROPERTIES
    LABELS "plot;system"
    TIMEOUT 600
    ENVIRONMENT
      "FLYSHIFT_PLOT=${PROJECT_SOURCE_DIR}/tools/plot/flyshift-plot;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/matplotlib")
endforeach()
