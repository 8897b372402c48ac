# The CAN contract. The codec headers are generated at build time from the DBC files by
# flyshift-dbc (built in this tree) into the build directory; nothing generated is committed.
#   flyshift::can   INTERFACE: codec_support.hpp plus generated flyshift/can/flyshift.hpp
#                   (namespace flyshift::can) and flyshift/can/flyshift_hil.hpp
#                   (namespace flyshift::can::hil).
set(flyshift_can_generated_dir ${CMAKE_CURRENT_BINARY_DIR}/include/flyshift/can)

# A cross build (firmware for a target) cannot run the flyshift-dbc it would build; point
# FLYSHIFT_HOST_DBC_TOOL at a host build's flyshift-dbc instead.
set(FLYSHIFT_HOST_DBC_TOOL "" CACHE FILEPATH "flyshift-dbc to run instead of building one")
if(FLYSHIFT_HOST_DBC_TOOL)
  set(flyshift_dbc_command ${FLYSHIFT_HOST_DBC_TOOL})
  set(flyshift_dbc_dependency ${FLYSHIFT_HOST_DBC_TOOL})
elseif(CMAKE_CROSSCOMPILING)
  message(FATAL_ERROR "a cross build runs the host's flyshift-dbc: configure with "
                      "-DFLYSHIFT_HOST_DBC_TOOL=HOST_BUILD/tools/dbc/flyshift-dbc "
                      "(tools/flyshift build cortex-m4f does)")
else()
  set(flyshift_dbc_command $<TARGET_FILE:flyshift-dbc>)
  set(flyshift_dbc_dependency flyshift-dbc)
endif()

function(flyshift_generate_can_header dbc_file header_name namespace_name)
  set(header ${flyshift_can_generated_dir}/${header_name})
  add_custom_command(
    OUTPUT ${header}
    COMMAND ${flyshift_dbc_command} generate ${CMAKE_CURRENT_SOURCE_DIR}/${dbc_file}
            --out ${header} --namespace ${namespace_name} --strict
    DEPENDS ${flyshift_dbc_dependency} ${CMAKE_CURRENT_SOURCE_DIR}/${dbc_file}
    COMMENT "Generating ${header_name} from ${dbc_file}"
    VERBATIM)
  set_property(GLOBAL APPEND PROPERTY flyshift_can_headers ${header})
endfunction()

flyshift_generate_can_header(flyshift.dbc flyshift.hpp flyshift::can)
flyshift_generate_can_header(flyshift_hil.dbc flyshift_hil.hpp flyshift::can::hil)
get_property(flyshift_can_headers GLOBAL PROPERTY flyshift_can_headers)
add_custom_target(flyshift_can_generate DEPENDS ${flyshift_can_headers})

add_library(flyshift_can INTERFACE)
target_include_directories(flyshift_can INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                  ${CMAKE_CURRENT_BINARY_DIR}/include)
# Interface libraries pass this dependency on to every target that links them.
add_dependencies(flyshift_can flyshift_can_generate)
add_library(flyshift::can ALIAS flyshift_can)
