add_subdirectory(hal)
add_subdirectory(plant)
