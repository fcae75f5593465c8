# Tests of rt_app/, one folder per source folder.

add_subdirectory(control)
add_subdirectory(app)
add_subdirectory(sim)
add_subdirectory(fault)
add_subdirectory(runtime)   # RT machinery
add_subdirectory(security)  # command authentication
