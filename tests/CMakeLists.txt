include(GoogleTest)
add_subdirectory(envs)
add_subdirectory(server)
add_subdirectory(clients)
