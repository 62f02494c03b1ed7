# One library per module; each links only the modules below it (see docs/architecture.md).
add_subdirectory(core)
add_subdirectory(image)
add_subdirectory(robot)
add_subdirectory(sim)
add_subdirectory(data)
add_subdirectory(agent)
add_subdirectory(experiments)
add_subdirectory(cli)
