# Repository hygiene checks (label lint): scripts over the committed tree, no build products needed.
add_test(NAME Lint.CommittedTextCitesOnlyWhatIsInTheRepository
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_references.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(Lint.CommittedTextCitesOnlyWhatIsInTheRepository PROPERTIES LABELS lint TIMEOUT 60)

# The layering (tests/lint/check_layering.sh): includes spelled from the repository root, no cycle between
# the source folders; plant_hil/ and io_drivers/ do not include the controller;
# svoc-plant, svoc-board-emu and svoc-fault link neither the controller nor svoc_rt_node (link lines and
# symbols), svoc-fault no SUNDIALS. Needs the three programs built (a Ninja build).
if(CMAKE_GENERATOR MATCHES "Ninja")
  add_test(NAME Lint.PlantSideAndFaultToolDoNotDependOnTheController
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(Lint.PlantSideAndFaultToolDoNotDependOnTheController PROPERTIES LABELS "lint;unit" TIMEOUT 120)
endif()
