# The installed tree (cmake/install.cmake): install into a temporary prefix, move it, run the installed
# svoc-sim on a paper case, build a find_package(svoc-hil) consumer against it.
add_test(NAME Install.InstalledTreeRunsAPaperCaseAndServesFindPackage
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CXX_COMPILER} ${CMAKE_GENERATOR})
set_tests_properties(Install.InstalledTreeRunsAPaperCaseAndServesFindPackage PROPERTIES LABELS integration TIMEOUT 600)
