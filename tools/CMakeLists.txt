# Host programs. Each subfolder is one tool or one tool library.
add_subdirectory(scenario)
add_subdirectory(sim)
add_subdirectory(dbc)
add_subdirectory(plant)
add_subdirectory(replay)
add_subdirectory(optimal)
