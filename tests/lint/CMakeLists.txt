# Repository hygiene checks (label lint): scripts over the committed tree, no build products needed.
add_test(NAME Lint.CommittedTextCitesOnlyWhatIsInTheRepository
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_references.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(Lint.CommittedTextCitesOnlyWhatIsInTheRepository PROPERTIES LABELS lint TIMEOUT 60)
