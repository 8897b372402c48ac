add_subdirectory(hal)
add_subdirectory(plant)
add_subdirectory(dbc)
add_subdirectory(tcu)
