# Tests of flyshift-tcu (firmware/targets/linux): unit/ runs anywhere (label unit, tcu),
# vcan/ on SocketCAN through tools/vcan/run-with-vcan (label vcan, tcu). Directory labels
# reach the subdirectories, hence one directory per label set.
if(NOT TARGET flyshift-tcu)
  return()
endif()
add_subdirectory(unit)
add_subdirectory(vcan)
add_subdirectory(package)
