# Virtual plant: equations (model/) apart from integration (solver/, the only code that includes SUNDIALS).
add_subdirectory(model)
add_subdirectory(solver)
add_subdirectory(app)  # svoc-plant (issue 4)
